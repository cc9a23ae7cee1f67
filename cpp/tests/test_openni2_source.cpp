// OpenNI2Source without a sensor attached: the error names the URI; options are validated.

#include "baxter_guard/io/openni2_source.hpp"

#include <gtest/gtest.h>

#include <vector>

using baxter_guard::io::DeviceError;
using baxter_guard::io::OpenNI2Options;
using baxter_guard::io::OpenNI2Source;
using baxter_guard::io::SourceState;

TEST(OpenNI2Source, NoDeviceGivesAClearErrorNamingTheUri) {
  std::vector<std::pair<SourceState, std::string>> changes;
  OpenNI2Source source("", {}, [&](SourceState s, const std::string& why) { changes.emplace_back(s, why); });
  try {
    source.start();
    GTEST_SKIP() << "an OpenNI2 device is attached";
  } catch (const DeviceError& e) {
    EXPECT_STREQ(
        e.what(),
        "OpenNI2 device '': no devices connected (is the sensor plugged in? for a Kinect v1 use --source freenect)");
  }
  EXPECT_EQ(source.state(), SourceState::Stopped);
  ASSERT_EQ(changes.size(), 2u);
  EXPECT_EQ(changes[0].first, SourceState::Connecting);
  EXPECT_EQ(changes[1].first, SourceState::Stopped);
  EXPECT_EQ(source.stats().received, 0u);
}

TEST(OpenNI2Source, MissingOniFileNamesThePath) {
  OpenNI2Source source("/nonexistent/recording.oni");
  try {
    source.start();
    FAIL() << "opened a file that does not exist";
  } catch (const DeviceError& e) {
    EXPECT_STREQ(e.what(), "OpenNI2 device '/nonexistent/recording.oni': no such .oni file");
  }
}

TEST(OpenNI2Source, RejectsAnUnsupportedDepthMode) {
  OpenNI2Options options;
  options.fps = 90;
  EXPECT_THROW(OpenNI2Source("", options), std::invalid_argument);
}

TEST(OpenNI2Source, StopWithoutStartIsHarmless) {
  OpenNI2Source source("#1");
  source.stop();
  EXPECT_EQ(source.state(), SourceState::Stopped);
}
