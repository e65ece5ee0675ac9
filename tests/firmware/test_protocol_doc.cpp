// docs/protocol.md's example session, replayed through the protocol: the documentation
// cannot drift from the firmware. In a ```session block, "> " lines are typed (1 s apart,
// with update() running in between) and the other lines are the exact answers expected.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.h"

namespace endo {
namespace {

TEST(ProtocolDoc, ExampleSessionMatchesTheFirmware) {
  std::ifstream in(std::string(ENDO_SOURCE_DIR) + "/docs/protocol.md");
  ASSERT_TRUE(in) << "docs/protocol.md missing";
  std::vector<std::string> lines;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```session", 0) == 0) {
      inside = true;
    } else if (inside && line.rfind("```", 0) == 0) {
      inside = false;
    } else if (inside) {
      lines.push_back(line);
    }
  }
  ASSERT_GT(lines.size(), 10u);
  test::RecordingBus bus;
  test::StringSink out;
  test::RamStore store;
  Controller controller(&kEndoBoard, bus, Mapping::kPaper);
  Protocol protocol(controller, out, &store, 0);
  uint32_t now = 0;
  protocol.begin(now);
  std::string expected;
  std::string actual = out.take();
  for (const std::string& line : lines) {
    if (line.rfind("> ", 0) == 0) {
      for (uint32_t i = 0; i < 1000; ++i) protocol.update(++now);
      actual += out.take();
      expected += line + "\n";
      actual += line + "\n";
      for (char c : line.substr(2) + "\n") protocol.receive(c, now);
      std::string answer = out.take();
      for (size_t p; (p = answer.find("\r\n")) != std::string::npos;) answer.replace(p, 2, "\n");
      actual += answer;
    } else {
      expected += line + "\n";
    }
  }
  for (size_t p; (p = actual.find("\r\n")) != std::string::npos;) actual.replace(p, 2, "\n");
  EXPECT_EQ(actual, expected);
}

}  // namespace
}  // namespace endo
