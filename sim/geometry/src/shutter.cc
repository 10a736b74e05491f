#include "sparksim/geometry/shutter.h"

#include <cmath>
#include <stdexcept>

#include "sparksim/geometry/option_error.h"

namespace sparksim {

double Shutter::FirstReadout() const {
  // ReadoutAt(v) = FirstReadout() + readout_s * (v + 0.5) / height; v = 0 is half a row in.
  switch (timestamp) {
    case Timestamp::kMiddle:
      // The middle row's mid-exposure at 0: readout(middle) - exposure / 2 = 0, the middle
      // row (v = height / 2 - 0.5) being read out half the readout after the top edge.
      return 0.5 * exposure_s - 0.5 * readout_s;
    case Timestamp::kReadoutStart:
      return 0.0;
    case Timestamp::kExposureStart:
      return exposure_s;
  }
  return 0.0;
}

double Shutter::ReadoutAt(double v, int height) const {
  return FirstReadout() + readout_s * (v + 0.5) / height;
}

void Shutter::Check() const {
  if (!(std::isfinite(exposure_s) && exposure_s >= 0.0 && exposure_s <= 1.0)) {
    throw OptionError("exposure_s", "must be within [0, 1] s");
  }
  if (!(std::isfinite(readout_s) && readout_s >= 0.0 && readout_s <= 1.0)) {
    throw OptionError("readout_s", "must be within [0, 1] s");
  }
}

const char* ShutterTimestampName(Shutter::Timestamp timestamp) {
  switch (timestamp) {
    case Shutter::Timestamp::kMiddle:
      return "middle";
    case Shutter::Timestamp::kReadoutStart:
      return "readout_start";
    case Shutter::Timestamp::kExposureStart:
      return "exposure_start";
  }
  return "middle";
}

Shutter::Timestamp ParseShutterTimestamp(const std::string& name) {
  for (const Shutter::Timestamp t : {Shutter::Timestamp::kMiddle, Shutter::Timestamp::kReadoutStart,
                                     Shutter::Timestamp::kExposureStart}) {
    if (name == ShutterTimestampName(t)) return t;
  }
  throw std::invalid_argument("unknown timestamp '" + name +
                              "'; expected middle, readout_start or exposure_start");
}

}  // namespace sparksim
