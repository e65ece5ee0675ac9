/**
 * @file device_stream.hpp
 * @brief Streaming a sequence of poses to the robot (or the twin) at a fixed rate, as
 * `endo path --device` does, with the timing and the read-back checked pose by pose.
 *
 * The robot is first moved to the first pose and waited for (an ordinary move, not timed).
 * Then pose i is sent at t0 + i / rate (the wall clock, steady), over the session's strict
 * ProtocolClient, one line in flight at a time (a strict pose line is about 50 of the
 * firmware's 62 bytes of budget), and the firmware's `duration` is set to one period so that
 * each pose's move lasts until the next one replaces it: the servos follow the path
 * continuously instead of stopping at every point. After a pose, when the time left before the
 * next slot allows it (1.25 times the read-back's running cost), one tendon servo (in turn) is read
 * back with `servo CH`: its target is what the firmware commanded for that pose, to be
 * compared with the host's prediction; the poses keep their slots first. At the end the robot
 * is waited for and every tendon servo read back.
 *
 * A pose is **late** when it went on the wire more than `late_ms` after its slot (default half
 * a period), **dropped** when the firmware did not take it (`error: ...`: nothing moved);
 * damaged lines the firmware asked for again (strict mode's resends) are counted apart, they
 * are not dropped.
 */
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "endo/host/device_session.hpp"

namespace endo::host {

/// How to stream.
struct StreamOptions {
  double rate_hz = 50;   ///< poses per second
  double late_ms = -1;   ///< lateness allowed; < 0: half a period
  bool readback = true;  ///< read one servo back after a pose where time allows (round robin)
};

/// One streamed pose.
struct StreamedPose {
  double scheduled_s = 0;  ///< slot, from the start of the stream
  double sent_s = 0;       ///< when its line went out
  double answered_s = 0;   ///< when its reply arrived
  bool ok = false;         ///< the firmware took it (ok move ...)
  std::string error;       ///< the firmware's reason when it did not
  bool late = false;
  int move_ms = 0;
  int clamped = 0;
  int readback_channel = -1;  ///< the servo read after it (-1: none)
  ServoReading readback;      ///< its reading
};

/// What a stream did.
struct StreamReport {
  std::vector<StreamedPose> poses;
  long late = 0;
  long dropped = 0;
  long resends = 0;    ///< lines sent again (damaged on the way), not lost
  long read_back = 0;  ///< poses after which a servo was read back
  double max_lag_ms = 0;
  double mean_lag_ms = 0;
  double seconds = 0;                      ///< from the first slot to the last reply
  std::vector<ServoReading> final_servos;  ///< every tendon servo after the last pose arrived
};

/// Progress: (poses sent, poses in total, late so far, dropped so far).
using StreamProgress = std::function<void(long, long, long, long)>;

/**
 * Streams the poses (deg on the wire: theta1 theta2 per segment, base first, each row as
 * wirePose() gives it) through the session at options.rate_hz.
 * @throws SerialError, DeviceError (a corrupted reply, a move that stops at the end)
 */
StreamReport streamPoses(DeviceSession& session, const std::vector<std::vector<double>>& poses_deg,
                         const StreamOptions& options, const StreamProgress& progress = {});

}  // namespace endo::host
