#include "client/dogctl/progress.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

TEST(FormatEtaTest, MinutesAndHours) {
  EXPECT_EQ(FormatEta(0), "0:00");
  EXPECT_EQ(FormatEta(4.4), "0:04");
  EXPECT_EQ(FormatEta(65), "1:05");
  EXPECT_EQ(FormatEta(3599.6), "1:00:00");
  EXPECT_EQ(FormatEta(3723), "1:02:03");
  EXPECT_EQ(FormatEta(-1), "--:--");
  EXPECT_EQ(FormatEta(1.0 / 0.0), "--:--");
}

TEST(FormatProgressBarTest, HalfWay) {
  // 45 of 100 in 3.6 s: 12.5 fps, 55 left -> 4.4 s.
  EXPECT_EQ(FormatProgressBar(45, 100, 3.6, 20),
            "[#########...........]  45/100 frames  12.5 fps  ETA 0:04");
}

TEST(FormatProgressBarTest, StartAndEnd) {
  EXPECT_EQ(FormatProgressBar(0, 8, 0.0, 4), "[....] 0/8 frames  0.0 fps  ETA --:--");
  EXPECT_EQ(FormatProgressBar(8, 8, 2.0, 4), "[####] 8/8 frames  4.0 fps  ETA 0:00");
  // done beyond total is clamped; total 0 gives an empty bar.
  EXPECT_EQ(FormatProgressBar(9, 8, 2.0, 4), "[####] 8/8 frames  4.0 fps  ETA 0:00");
  EXPECT_EQ(FormatProgressBar(0, 0, 1.0, 4), "[....] 0/0 frames  0.0 fps  ETA --:--");
}

TEST(FormatProgressLineTest, PlainLine) {
  EXPECT_EQ(FormatProgressLine("replay", 45, 100, 3.6),
            "replay: 45/100 frames (45%), 12.5 fps, ETA 0:04");
  EXPECT_EQ(FormatProgressLine("replay", 0, 0, 0), "replay: 0/0 frames (100%), 0.0 fps, ETA --:--");
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  for (int c; (c = std::fgetc(f)) != EOF;) text.push_back(static_cast<char>(c));
  return text;
}

TEST(ProgressReporterTest, LineModePrintsPeriodically) {
  std::unique_ptr<std::FILE, FileCloser> file(std::tmpfile());
  ASSERT_NE(file, nullptr);
  using std::chrono::milliseconds;
  ProgressReporter progress(file.get(), /*tty=*/false, "replay", 10, milliseconds(100),
                            milliseconds(1000));
  const auto t0 = ProgressReporter::Clock::now();
  progress.Update(1, t0 + milliseconds(10));    // before the first interval: nothing
  progress.Update(5, t0 + milliseconds(1500));  // printed
  progress.Update(6, t0 + milliseconds(1600));  // too soon after the last line
  progress.Finish(10, t0 + milliseconds(2000));
  const std::string text = Contents(file.get());
  EXPECT_EQ(text.find("1/10"), std::string::npos) << text;
  EXPECT_NE(text.find("replay: 5/10 frames (50%)"), std::string::npos) << text;
  EXPECT_EQ(text.find("6/10"), std::string::npos) << text;
  EXPECT_NE(text.find("replay: 10/10 frames (100%)"), std::string::npos) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos) << "no carriage returns outside a terminal";
}

TEST(ProgressReporterTest, TtyModeRedrawsOneLine) {
  std::unique_ptr<std::FILE, FileCloser> file(std::tmpfile());
  ASSERT_NE(file, nullptr);
  using std::chrono::milliseconds;
  ProgressReporter progress(file.get(), /*tty=*/true, "replay", 4, milliseconds(100),
                            milliseconds(1000));
  const auto t0 = ProgressReporter::Clock::now();
  progress.Update(1, t0 + milliseconds(1));    // first draw is immediate
  progress.Update(2, t0 + milliseconds(50));   // rate-limited
  progress.Update(3, t0 + milliseconds(200));  // drawn
  progress.Finish(4, t0 + milliseconds(250));
  const std::string text = Contents(file.get());
  EXPECT_NE(text.find("\r[#"), std::string::npos) << text;
  EXPECT_NE(text.find("1/4 frames"), std::string::npos) << text;
  EXPECT_EQ(text.find("2/4 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("3/4 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("4/4 frames"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << "one line, redrawn in place";
}

}  // namespace
}  // namespace dog::dogctl
