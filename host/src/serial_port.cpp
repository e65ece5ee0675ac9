// termios serial port (transport only): see serial_port.hpp.
#include "endo/host/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace endo::host {

namespace {

using Clock = std::chrono::steady_clock;

speed_t baudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    default:
      return 0;
  }
}

bool isDisconnect(int err) { return err == EIO || err == ENXIO || err == ENODEV || err == EPIPE; }

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() > 0 ? static_cast<int>(left.count()) : 0;
}

}  // namespace

SerialPort SerialPort::open(const std::string& path, int baud) {
  const speed_t speed = baudConstant(baud);
  if (speed == 0) {
    throw SerialError(SerialError::Kind::kOpen,
                      path + ": unsupported baud rate " + std::to_string(baud));
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    std::string hint;
    if (err == ENOENT) hint = " (is the board plugged in / the twin running?)";
    if (err == EACCES) hint = " (add yourself to the dialout group)";
    if (err == EBUSY) hint = " (another program has it open)";
    throw SerialError(SerialError::Kind::kOpen,
                      path + ": cannot open: " + std::strerror(err) + hint);
  }
  SerialPort port(fd, path);
  if (!isatty(fd)) {
    port.fail(SerialError::Kind::kOpen, "is not a serial port (not a tty)");
  }
  // Exclusive: a second program on the same port would steal half of the replies.
  if (ioctl(fd, TIOCEXCL) != 0 && errno != ENOTTY) {
    port.fail(SerialError::Kind::kOpen, std::string("TIOCEXCL: ") + std::strerror(errno));
  }
  termios tio;
  if (tcgetattr(fd, &tio) != 0) {
    port.fail(SerialError::Kind::kOpen, std::string("tcgetattr: ") + std::strerror(errno));
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;  // ignore modem lines for reading, enable the receiver
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    port.fail(SerialError::Kind::kOpen, std::string("tcsetattr: ") + std::strerror(errno));
  }
  return port;
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(other.fd_), path_(std::move(other.path_)), buffer_(std::move(other.buffer_)) {
  other.fd_ = -1;
}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    buffer_ = std::move(other.buffer_);
    other.fd_ = -1;
  }
  return *this;
}

SerialPort::~SerialPort() { close(); }

void SerialPort::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

void SerialPort::fail(SerialError::Kind kind, const std::string& what) const {
  throw SerialError(kind, path_ + ": " + what);
}

void SerialPort::write(std::string_view bytes, int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!bytes.empty()) {
    pollfd p{fd_, POLLOUT, 0};
    const int rc = poll(&p, 1, remaining_ms(deadline));
    if (rc < 0 && errno == EINTR) continue;
    if (rc == 0) fail(SerialError::Kind::kTimeout, "write timed out (device not taking data)");
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      fail(SerialError::Kind::kDisconnected, "device disconnected (hang-up while writing)");
    }
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EAGAIN || errno == EINTR) continue;
      fail(isDisconnect(errno) ? SerialError::Kind::kDisconnected : SerialError::Kind::kIo,
           std::string("write: ") + std::strerror(errno));
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
}

void SerialPort::writeLine(std::string_view line, int timeout_ms) {
  std::string s(line);
  s += '\n';
  write(s, timeout_ms);
}

bool SerialPort::fill(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  int rc;
  do {
    rc = poll(&p, 1, timeout_ms);
  } while (rc < 0 && errno == EINTR);
  if (rc < 0) fail(SerialError::Kind::kIo, std::string("poll: ") + std::strerror(errno));
  if (rc == 0) return false;
  if (p.revents & POLLIN) {
    char buf[512];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) {
      buffer_.append(buf, static_cast<size_t>(n));
      return true;
    }
    if (n == 0) fail(SerialError::Kind::kDisconnected, "device disconnected (end of file)");
    if (errno == EAGAIN || errno == EINTR) return true;
    fail(isDisconnect(errno) ? SerialError::Kind::kDisconnected : SerialError::Kind::kIo,
         std::string("device disconnected (read: ") + std::strerror(errno) + ")");
  }
  if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
    fail(SerialError::Kind::kDisconnected, "device disconnected (hang-up)");
  }
  return true;
}

std::optional<std::string> SerialPort::readLine(int timeout_ms) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  for (bool first = true;; first = false) {
    const size_t nl = buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    const int left = remaining_ms(deadline);
    // Always look at the port once, even with timeout 0 (a non-blocking poll for a line).
    if (left == 0 && !first) return std::nullopt;
    if (!fill(left) && left == 0) return std::nullopt;
  }
}

std::vector<std::string> SerialPort::waitForBoot(int quiet_ms, int max_ms) {
  std::vector<std::string> lines;
  const auto deadline = Clock::now() + std::chrono::milliseconds(max_ms);
  bool heard = !buffer_.empty();
  for (;;) {
    const int left = remaining_ms(deadline);
    if (left == 0) break;
    // Before the first byte wait as long as allowed (the bootloader is silent); after it,
    // only until the banner stops.
    const bool got = fill(heard ? std::min(quiet_ms, left) : left);
    for (size_t nl; (nl = buffer_.find('\n')) != std::string::npos;) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      lines.push_back(std::move(line));
    }
    if (!got) break;
    heard = true;
  }
  return lines;
}

std::string SerialPort::readSome(int timeout_ms) {
  if (buffer_.empty()) {
    fill(timeout_ms);
  }
  std::string out;
  out.swap(buffer_);
  return out;
}

void SerialPort::discardInput() {
  tcflush(fd_, TCIFLUSH);
  buffer_.clear();
}

}  // namespace endo::host
