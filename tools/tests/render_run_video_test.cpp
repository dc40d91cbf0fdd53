// render_run --video: the animation of a run decodes (OpenCV's own reader), has the frames
// asked for, the picture's size, and shows the robot moving (first and last frames differ
// where the robot was and is). The run is a synthetic truth log: the first go-ahead of
// §3.1, from (3,3) south to (3,9), in 50 ticks.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

namespace {

std::string shell_quote(const std::string& s) { return "'" + s + "'"; }

TEST(RenderRunVideo, DecodesWithTheFramesAskedForAndShowsTheRobotMove) {
  const std::string dir = ::testing::TempDir();
  const std::string truth = dir + "/render_run_video_test.truth", video = dir + "/render_run_video_test.mp4";
  {
    std::ofstream t(truth);
    t << "# truth log: t_s x_m y_m theta_rad event [action_id action ok]\n";
    for (int i = 0; i <= 50; ++i)
      t << 0.05 * i << " 1.5 " << -(1.5 + 3.0 * i / 50.0) << " -1.5708 tick\n";
    t << "2.5 1.5 -4.5 -1.5708 end 1 go-ahead ok\n";
  }
  std::remove(video.c_str());
  const std::string cmd = std::string(RIG_RENDER_RUN) + " --map " + shell_quote(RIG_MAPS_DIR "/etl1975.map") +
                          " --truth " + shell_quote(truth) + " --out " + shell_quote(dir + "/render_run_video_test.png") +
                          " --video " + shell_quote(video) + " --video-frames 20 > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened()) << video;
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), 20);
  // The picture's size: 19 x 17 cells of 36 px, margins of 24 px, a legend of 120 px.
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)), 19 * 36 + 48);
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT)), 17 * 36 + 48 + 120);
  cv::Mat first, frame, last;
  int decoded = 0;
  while (cap.read(frame)) {
    if (decoded == 0) first = frame.clone();
    last = frame.clone();
    ++decoded;
  }
  EXPECT_EQ(decoded, 20);
  ASSERT_FALSE(first.empty());
  // The robot (a filled orange disc) at (3,3) first, at (3,9) last: the pixel at each
  // cell centre, (24 + 3.5 * 36, 24 + y.5 * 36), is the robot's in one frame only.
  const auto orange = [](const cv::Mat& m, int cx, int cy) {
    const cv::Vec3b p = m.at<cv::Vec3b>(24 + cy * 36 + 18, 24 + cx * 36 + 18);  // BGR
    return p[2] > 180 && p[1] > 60 && p[1] < 170 && p[0] < 80;
  };
  EXPECT_TRUE(orange(first, 3, 3));
  EXPECT_FALSE(orange(first, 3, 9));
  EXPECT_TRUE(orange(last, 3, 9));
  EXPECT_FALSE(orange(last, 3, 3));
}

TEST(RenderRunVideo, NeedsTheTruth) {
  const std::string cmd = std::string(RIG_RENDER_RUN) + " --map " + shell_quote(RIG_MAPS_DIR "/etl1975.map") +
                          " --out /dev/null --video /dev/null 2> /dev/null";
  EXPECT_NE(std::system(cmd.c_str()), 0);
}

}  // namespace
