#include "sparksim/core/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_group.h>

namespace sparksim {

std::vector<std::exception_ptr> ParallelForEachIndex(std::size_t n,
                                                     const std::function<void(std::size_t)>& body) {
  std::vector<std::exception_ptr> errors(n);
  tbb::task_group_context own_context(tbb::task_group_context::isolated);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n, 1),
      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          try {
            body(i);
          } catch (...) {
            errors[i] = std::current_exception();
          }
        }
      },
      tbb::simple_partitioner(), own_context);
  return errors;
}

void RethrowFirst(const std::vector<std::exception_ptr>& errors) {
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace sparksim
