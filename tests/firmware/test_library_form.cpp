// The Arduino library's own files agree with each other and with the firmware: one version
// (library.properties, library.json, the banner's ENDO_FIRMWARE_VERSION), the fields the
// Arduino Library Specification 1.5 requires, and keywords.txt separated by real tabs.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "endo/core/protocol.h"

namespace endo {
namespace {

std::string readFile(const std::string& relative) {
  std::ifstream in(std::string(ENDO_SOURCE_DIR) + "/" + relative, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::map<std::string, std::string> properties() {
  std::map<std::string, std::string> out;
  std::istringstream lines(readFile("library.properties"));
  std::string line;
  while (std::getline(lines, line)) {
    const size_t eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

TEST(LibraryForm, OneVersionEverywhere) {
  const std::string version = properties()["version"];
  EXPECT_EQ(version, ENDO_FIRMWARE_VERSION);
  EXPECT_NE(readFile("library.json").find("\"version\": \"" + version + "\""), std::string::npos)
      << "library.json names another version than library.properties (" << version << ")";
}

TEST(LibraryForm, EveryRequiredPropertyIsThere) {
  const std::map<std::string, std::string> p = properties();
  for (const char* key : {"name", "version", "author", "maintainer", "sentence", "paragraph",
                          "category", "url", "architectures"}) {
    EXPECT_FALSE(p.count(key) == 0 || p.at(key).empty()) << key;
  }
  EXPECT_EQ(p.at("category"), "Device Control");
}

TEST(LibraryForm, KeywordsAreSeparatedByTabs) {
  std::istringstream lines(readFile("keywords.txt"));
  std::string line;
  int keywords = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    ++keywords;
    EXPECT_NE(line.find('\t'), std::string::npos) << line;
    EXPECT_EQ(line.find(' '), std::string::npos) << line;
  }
  EXPECT_GT(keywords, 50);
}

}  // namespace
}  // namespace endo
