#include "client/dogctl/flags.h"

#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

using ::testing::HasSubstr;

struct Values {
  std::string file, server = "localhost:50051", rate = "max";
  int64_t frames = 3;
  double speed = 0.5;
  bool stream = false;
};

FlagParser MakeParser(Values& v) {
  FlagParser parser("dogctl test", "A test command.");
  parser.AddPositional("FILE", "Input", &v.file);
  parser.AddString("server", "ADDR", "Server address", &v.server);
  parser.AddChoice("rate", {"realtime", "max"}, "Pacing", &v.rate);
  parser.AddInt("frames", "N", "Frame count", &v.frames, 1, 10);
  parser.AddDouble("speed", "MPS", "Speed", &v.speed, 0.0, 5.0);
  parser.AddBool("stream", "Use a stream", &v.stream);
  return parser;
}

absl::Status Parse(FlagParser& parser, std::vector<std::string> args) { return parser.Parse(args); }

TEST(FlagParserTest, ParsesAllForms) {
  Values v;
  FlagParser parser = MakeParser(v);
  ASSERT_TRUE(Parse(parser, {"in.dogrec", "--server", "h:1", "--rate=realtime", "--frames", "7",
                             "--speed=1.5", "--stream"})
                  .ok());
  EXPECT_EQ(v.file, "in.dogrec");
  EXPECT_EQ(v.server, "h:1");
  EXPECT_EQ(v.rate, "realtime");
  EXPECT_EQ(v.frames, 7);
  EXPECT_EQ(v.speed, 1.5);
  EXPECT_TRUE(v.stream);
  EXPECT_TRUE(parser.IsSet("server"));
  EXPECT_FALSE(parser.help_requested());
}

TEST(FlagParserTest, DefaultsStayWhenUnset) {
  Values v;
  FlagParser parser = MakeParser(v);
  ASSERT_TRUE(Parse(parser, {"x"}).ok());
  EXPECT_EQ(v.server, "localhost:50051");
  EXPECT_EQ(v.frames, 3);
  EXPECT_FALSE(v.stream);
  EXPECT_FALSE(parser.IsSet("server"));
}

TEST(FlagParserTest, ErrorsNameTheFlag) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"x", "--bogus"}, "unknown flag --bogus"},
      {{"x", "--server"}, "--server: missing value (expected ADDR)"},
      {{"x", "--rate", "fast"}, "--rate: expected one of realtime, max; got 'fast'"},
      {{"x", "--frames", "ten"}, "--frames: expected an integer, got 'ten'"},
      {{"x", "--frames", "11"}, "--frames: expected a value in [1, 10], got 11"},
      {{"x", "--speed", "-1"}, "--speed: expected a value in [0, 5], got -1"},
      {{"x", "--speed", "nan"}, "--speed: expected a value in [0, 5], got nan"},
      {{"x", "--stream=yes"}, "--stream: takes no value"},
      {{"x", "y"}, "unexpected argument 'y'"},
      {{}, "missing argument FILE"},
      {{"x", "-q"}, "unknown flag -q"},
  };
  for (const Case& c : cases) {
    Values v;
    FlagParser parser = MakeParser(v);
    absl::Status status = Parse(parser, c.args);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_THAT(std::string(status.message()), HasSubstr(c.message));
  }
}

TEST(FlagParserTest, RequiredFlag) {
  Values v;
  FlagParser parser = MakeParser(v);
  parser.Require("rate");
  EXPECT_THAT(std::string(Parse(parser, {"x"}).message()),
              HasSubstr("--rate: required (expected realtime|max)"));
  Values w;
  FlagParser ok = MakeParser(w);
  ok.Require("rate");
  EXPECT_TRUE(Parse(ok, {"x", "--rate", "max"}).ok());
}

TEST(FlagParserTest, HelpStopsParsingAndUsageListsFlags) {
  Values v;
  FlagParser parser = MakeParser(v);
  parser.Require("rate");
  ASSERT_TRUE(Parse(parser, {"--help", "--bogus"}).ok());
  EXPECT_TRUE(parser.help_requested());
  const std::string usage = parser.Usage();
  EXPECT_THAT(usage, HasSubstr("Usage: dogctl test FILE [flags]"));
  EXPECT_THAT(usage, HasSubstr("A test command."));
  EXPECT_THAT(usage, HasSubstr("--server ADDR"));
  EXPECT_THAT(usage, HasSubstr("(default: localhost:50051)"));
  EXPECT_THAT(usage, HasSubstr("--rate realtime|max"));
  EXPECT_THAT(usage, HasSubstr("(required)"));
  EXPECT_THAT(usage, HasSubstr("--stream\n"));
}

}  // namespace
}  // namespace dog::dogctl
