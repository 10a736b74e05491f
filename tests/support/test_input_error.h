// Shared test helper: bad input must throw InputError naming the file, line and key.
#pragma once

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "sparksim/core/error.h"

namespace sparksim {

// Expects `load` to throw an InputError naming `file`, `line` and `key`; its message must
// contain `file:line` (when line > 0), the quoted key (when not empty) and `fragment` (when
// given).
inline void ExpectInputError(const std::function<void()>& load, const std::string& file, int line,
                             const std::string& key, const std::string& fragment = "") {
  try {
    load();
    ADD_FAILURE() << "expected an InputError at " << file << ":" << line << " key " << key;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string what = e.what();
    if (line > 0) {
      EXPECT_NE(what.find(file + ":" + std::to_string(line)), std::string::npos) << what;
    }
    if (!key.empty()) {
      EXPECT_NE(what.find("'" + key + "'"), std::string::npos) << what;
    }
    if (!fragment.empty()) {
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
}

}  // namespace sparksim
