// Poses streamed at a fixed rate: one line in flight, a servo read back after each, lateness
// and refusals counted (device_stream.hpp).
#include "endo/host/device_stream.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace endo::host {

namespace {

std::string poseLine(const std::vector<double>& deg) {
  std::string line = "pose";
  for (double v : deg) line.append(" ").append(formatNumber(v, 2));
  return line;
}

}  // namespace

StreamReport streamPoses(DeviceSession& session, const std::vector<std::vector<double>>& poses_deg,
                         const StreamOptions& options, const StreamProgress& progress) {
  using Clock = std::chrono::steady_clock;
  StreamReport report;
  if (poses_deg.empty()) return report;
  if (!(options.rate_hz > 0)) throw DeviceError("stream: the rate must be positive");
  const double period_s = 1.0 / options.rate_hz;
  const double late_s = options.late_ms >= 0 ? options.late_ms / 1000.0 : period_s / 2;
  ProtocolClient& client = session.client();
  const std::vector<int> channels = tendonChannels(session.robot().core);
  const std::string& port = session.port();

  // To the start of the path at the ordinary speed, then every move lasts one period.
  session.movePose(poses_deg.front(), port + ": path start");
  session.setDuration(static_cast<int>(std::lround(period_s * 1000.0)), port + ": stream set-up");
  const long resends_before = client.stats().resends;

  const auto t0 = Clock::now();
  auto seconds = [&](Clock::time_point t) { return std::chrono::duration<double>(t - t0).count(); };
  double lag_sum = 0;
  // A read-back's cost, first from its bytes on the wire (`#N servo CH*HH` and an answer of
  // about 60 characters, 10 bits each), then learnt as the stream goes.
  double readback_cost_s = 76.0 * 10.0 / std::max(1, session.link().baud);
  report.poses.reserve(poses_deg.size());
  for (size_t i = 0; i < poses_deg.size(); ++i) {
    StreamedPose p;
    p.scheduled_s = static_cast<double>(i) * period_s;
    // Sleep to just before the slot, then yield until it: a sleep alone wakes up to a
    // scheduler tick late on a busy machine.
    const auto slot = t0 + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(p.scheduled_s));
    std::this_thread::sleep_until(slot - std::chrono::microseconds(1500));
    while (Clock::now() < slot) std::this_thread::yield();
    p.sent_s = seconds(Clock::now());
    const Reply reply = client.request(poseLine(poses_deg[i]));
    p.answered_s = seconds(Clock::now());
    const double lag = p.sent_s - p.scheduled_s;
    lag_sum += lag;
    report.max_lag_ms = std::max(report.max_lag_ms, lag * 1000.0);
    p.late = lag > late_s;
    report.late += p.late;
    p.ok = reply.ok;
    if (reply.ok) {
      if (std::sscanf(reply.data.c_str(), "move %d ms", &p.move_ms) != 1) {
        throw DeviceError(port + ": path point " + std::to_string(i) + ": unexpected answer `" +
                          reply.final_line + "`");
      }
      const size_t c = reply.data.find("clamped ");
      if (c != std::string::npos) p.clamped = std::atoi(reply.data.c_str() + c + 8);
    } else {
      p.error = reply.data;
      ++report.dropped;
    }
    // A read-back only where it fits before the next slot: the poses keep their time, the
    // servos are checked as often as the link allows (and all of them at the end).
    const double next_slot_s = static_cast<double>(i + 1) * period_s;
    if (options.readback && !channels.empty() &&
        (i + 1 == poses_deg.size() ||
         next_slot_s - seconds(Clock::now()) > 1.25 * readback_cost_s + 0.0005)) {
      const double asked = seconds(Clock::now());
      p.readback_channel = channels[static_cast<size_t>(report.read_back) % channels.size()];
      p.readback = client.servo(p.readback_channel, port + ": path point " + std::to_string(i));
      readback_cost_s = 0.7 * readback_cost_s + 0.3 * (seconds(Clock::now()) - asked);
      ++report.read_back;
    }
    report.poses.push_back(std::move(p));
    if (progress) {
      progress(static_cast<long>(i + 1), static_cast<long>(poses_deg.size()), report.late,
               report.dropped);
    }
  }
  report.seconds = seconds(Clock::now());
  report.mean_lag_ms = 1000.0 * lag_sum / static_cast<double>(poses_deg.size());
  report.resends = client.stats().resends - resends_before;
  session.setDuration(0, port + ": stream end");
  report.final_servos = session.arriveAndRead(port + ": path end").servos;
  return report;
}

}  // namespace endo::host
