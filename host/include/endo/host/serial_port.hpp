/**
 * @file serial_port.hpp
 * @brief A line-oriented serial port over termios: the same code for a real board
 * (/dev/ttyACM0, /dev/ttyUSB0) and for the digital twin's pty. Transport only: what the lines
 * mean (replies, checksums, sequence numbers, flow control) is protocol_client.hpp's.
 *
 * The port is opened raw (8N1, no flow control, no echo, no CR/LF translation) at the asked
 * baud rate, non-blocking, and every read waits with poll() and a timeout. Failures come back
 * as SerialError with a kind a program can act on: the device vanished (unplugged, EIO, ENXIO,
 * hang-up), it stayed silent, or a timeout ran out.
 *
 * Opening an Uno's port pulses DTR and resets the board: the bootloader runs for about a second
 * and the sketch then prints its banner. waitForBoot() handles that: it collects lines until
 * the port has been quiet for a while (or gives up after a maximum), so that the first command
 * is not eaten by the bootloader.
 */
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace endo::host {

/// What went wrong on a serial port.
class SerialError : public std::runtime_error {
 public:
  /// Categories a caller can turn into exit codes.
  enum class Kind {
    kOpen,          ///< the port could not be opened or configured
    kDisconnected,  ///< the device went away (EIO, ENXIO, ENODEV, hang-up, end of file)
    kTimeout,       ///< no complete reply within the timeout (bytes may have arrived)
    kSilent,        ///< nothing at all arrived within the timeout
    kIo             ///< another read/write error
  };
  /// An error of a kind with a message naming the port.
  SerialError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  /// The category.
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

/// An open serial port. Move-only; closes on destruction.
class SerialPort {
 public:
  /**
   * Opens and configures a port (raw 8N1, no flow control, exclusive access).
   * @param path  device path, e.g. /dev/ttyACM0 or the twin's /dev/pts/N
   * @param baud  one of the standard rates (9600 ... 1000000)
   * @throws SerialError kOpen with the OS's reason
   */
  static SerialPort open(const std::string& path, int baud = 115200);
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  /// Writes all bytes, waiting at most timeout_ms for the device to take them.
  void write(std::string_view bytes, int timeout_ms = 2000);
  /// Writes a line followed by "\n".
  void writeLine(std::string_view line, int timeout_ms = 2000);
  /**
   * Reads one line (without its "\n" and any trailing "\r").
   * @return the line, or nullopt when timeout_ms passed without a complete line
   * @throws SerialError kDisconnected when the device went away
   */
  std::optional<std::string> readLine(int timeout_ms);
  /**
   * Collects the boot output: lines until the port has been quiet for quiet_ms after the
   * last byte, or max_ms in all. Returns the complete lines seen (an incomplete last line is
   * kept for the next readLine()).
   */
  std::vector<std::string> waitForBoot(int quiet_ms, int max_ms);
  /**
   * Returns whatever bytes arrive within timeout_ms (buffered ones first), complete lines or
   * not: for interactive consoles. "" on timeout.
   * @throws SerialError kDisconnected when the device went away
   */
  std::string readSome(int timeout_ms);
  /// Discards whatever has arrived and not been read.
  void discardInput();
  /// True when bytes of an incomplete line are buffered.
  bool hasPartialLine() const { return !buffer_.empty(); }
  /// The path this port was opened with.
  const std::string& path() const { return path_; }
  /// Closes the port (also done by the destructor).
  void close();

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  /// Waits up to timeout_ms for input and appends it to buffer_; false on timeout.
  bool fill(int timeout_ms);
  [[noreturn]] void fail(SerialError::Kind kind, const std::string& what) const;

  int fd_ = -1;
  std::string path_;
  std::string buffer_;
};

}  // namespace endo::host
