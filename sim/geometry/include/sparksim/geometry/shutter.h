// The camera's shutter: when each image row gathers light, in seconds relative to the frame's
// timestamp.
//
// Rows are read out top to bottom (image v growing) over `readout_s`; each row integrates
// light for `exposure_s` and ends its exposure when it is read out. Time is a continuous
// function of the image coordinate v (pixel centres at integer v, the image spanning
// [-0.5, height - 0.5]): the point at v is read out at
//   ReadoutAt(v) = first_readout + readout_s * (v + 0.5) / height,
// so row r is read out at the time of its centre, v = r. A real sensor reads whole rows; the
// continuous model differs from it by at most half a row's time (readout_s / height / 2,
// 14 us at 30 ms over 1080 rows), far below anything that moves a keypoint by a pixel.
// Global shutter: readout_s = 0 (every row at once); a still: exposure_s = 0 as well.
//
// The timestamp (what the frame's time names; drivers differ, so it is the camera's to say):
//   middle          the middle of the exposure of the middle row (v = height / 2 - 0.5): the
//                   frame's centre in time, symmetric around it        (default)
//   readout_start   the first row's readout, the end of its exposure (V4L2's start-of-frame
//                   event on most MIPI CSI-2 receivers)
//   exposure_start  the start of the first row's exposure (a trigger pulse)
#pragma once

#include <string>

namespace sparksim {

struct Shutter {
  enum class Timestamp { kMiddle, kReadoutStart, kExposureStart };

  double exposure_s = 0.0;  // each row's integration time, s (>= 0, at most 1)
  double readout_s = 0.0;   // first row's readout to the last's, s (>= 0, at most 1)
  Timestamp timestamp = Timestamp::kMiddle;

  // Neither exposure nor readout: every point at the timestamp, an ideal still.
  bool still() const { return exposure_s == 0.0 && readout_s == 0.0; }
  // The time the image's top edge (v = -0.5) is read out, relative to the timestamp.
  double FirstReadout() const;
  // The time the point at image row coordinate v of an image `height` rows tall is read out
  // (the end of its exposure).
  double ReadoutAt(double v, int height) const;
  // The middle of that point's exposure: the instant its label refers to.
  double MidExposureAt(double v, int height) const { return ReadoutAt(v, height) - 0.5 * exposure_s; }
  // MidExposureAt(v) = offset + slope * v: the constants, for solvers.
  double MidExposureOffset(int height) const { return MidExposureAt(0.0, height); }
  double MidExposureSlope(int height) const { return readout_s / height; }
  // The frame's time window: from the start of the top edge's exposure to the bottom edge's
  // readout (v from -0.5 to height - 0.5).
  double WindowStart() const { return FirstReadout() - exposure_s; }
  double WindowEnd() const { return FirstReadout() + readout_s; }

  // OptionError naming the field ("exposure_s") unless both times are finite and in [0, 1].
  void Check() const;
};

const char* ShutterTimestampName(Shutter::Timestamp timestamp);
// Throws std::invalid_argument for a name other than middle, readout_start, exposure_start.
Shutter::Timestamp ParseShutterTimestamp(const std::string& name);

}  // namespace sparksim
