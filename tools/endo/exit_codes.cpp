#include "exit_codes.hpp"

namespace endo::tool {

const char* exitCodeTable() {
  return "Exit codes (every command):\n"
         "  0   ok\n"
         "  1   failed: the robot answered error or replied out of protocol, a solve did not\n"
         "      converge, a result was not finite, an output could not be written\n"
         "  2   bad robot file (cannot be read, or invalid: FILE:LINE:COL: FIELD: what)\n"
         "  3   the serial device disconnected\n"
         "  4   timeout: no reply, or an incomplete one\n"
         "  5   the serial port could not be opened\n"
         "  64  usage error: unknown command or option, bad or out-of-range value\n";
}

}  // namespace endo::tool
