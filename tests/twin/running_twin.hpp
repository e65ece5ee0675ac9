// The twin in a thread with its UART on a pty, for tests that talk to it through the host's
// serial client (endo::host::SerialPort), the same code that talks to /dev/ttyACM0.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "endo/twin/pty_bridge.hpp"
#include "endo/twin/twin.hpp"

namespace endo::twin::test {

/// Runs a twin in its own thread; pausing stops the simulation (a silent board).
class RunningTwin {
 public:
  /**
   * @param options   the twin (firmware, robot, line noise)
   * @param pace      simulated seconds per wall-clock second at most (4: four times faster
   *                  than real time, so wall-clock timeouts mean something; 1: real time)
   * @param pre_run_s simulated time run before the bridge starts (boot with nobody connected)
   */
  explicit RunningTwin(const TwinOptions& options, double pace = 4, double pre_run_s = 0) {
    twin_ = std::make_unique<Twin>(options);
    bridge_ = std::make_unique<PtyBridge>();
    twin_->runFor_us(pre_run_s * 1e6);
    bridge_->pump(*twin_);
    thread_ = std::thread([this, pace] {
      const auto wall0 = std::chrono::steady_clock::now();
      const double t0 = twin_->time_s();
      while (!stop_) {
        if (!paused_) twin_->runFor_us(1000);
        bridge_->pump(*twin_);
        std::this_thread::sleep_until(wall0 +
                                      std::chrono::duration<double>((twin_->time_s() - t0) / pace));
        if (paused_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  }
  ~RunningTwin() { stopAndClose(); }
  RunningTwin(const RunningTwin&) = delete;
  RunningTwin& operator=(const RunningTwin&) = delete;

  /// Stops the simulation and closes the pty (the client sees a hang-up).
  void stopAndClose() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    bridge_.reset();
  }
  /// The pty's slave path (valid until stopAndClose()).
  const std::string& path() const { return path_ = bridge_->path(); }
  void pause(bool p) { paused_ = p; }
  /// The twin; read it only after stopAndClose() or while paused (the thread runs it).
  const Twin& twin() const { return *twin_; }
  size_t held() const { return bridge_->heldBytes(); }

 private:
  std::unique_ptr<Twin> twin_;
  std::unique_ptr<PtyBridge> bridge_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> paused_{false};
  mutable std::string path_;
};

}  // namespace endo::twin::test
