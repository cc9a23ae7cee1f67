// FreenectSource on the real libfreenect without a Kinect attached: clear errors, validated options.

#include "baxter_guard/io/freenect_source.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

using baxter_guard::io::DeviceError;
using baxter_guard::io::FreenectDepth;
using baxter_guard::io::FreenectOptions;
using baxter_guard::io::FreenectSource;
using baxter_guard::io::SourceState;

TEST(FreenectSource, NoDeviceGivesAClearError) {
  if (baxter_guard::io::freenectDeviceCount() > 0) GTEST_SKIP() << "a Kinect is attached";
  std::vector<SourceState> changes;
  FreenectSource source({}, [&](SourceState s, const std::string&) { changes.push_back(s); });
  try {
    source.start();
    FAIL() << "started without a device";
  } catch (const DeviceError& e) {
    EXPECT_STREQ(e.what(),
                 "Kinect v1 #0 (libfreenect): no Kinect found on USB (plugged in, and powered by its own "
                 "mains adapter?)");
  }
  EXPECT_EQ(source.state(), SourceState::Stopped);
  EXPECT_EQ(changes, (std::vector<SourceState>{SourceState::Connecting, SourceState::Stopped}));
}

TEST(FreenectSource, RejectsANegativeDeviceIndex) {
  FreenectOptions options;
  options.device_index = -1;
  EXPECT_THROW(FreenectSource{options}, std::invalid_argument);
}

TEST(FreenectSource, MillimetreModeIsRefusedUnderFakenect) {
  ::setenv("FAKENECT_PATH", "/tmp/some-dump", 1);
  FreenectSource source;  // depth = mm
  try {
    source.start();
    FAIL() << "mm mode started under fakenect";
  } catch (const DeviceError& e) {
    EXPECT_STREQ(e.what(),
                 "Kinect v1 #0 (libfreenect): fakenect (FAKENECT_PATH=/tmp/some-dump) replays raw 11-bit "
                 "depth only; use --freenect-depth raw");
  }
  ::unsetenv("FAKENECT_PATH");
}

TEST(FreenectSource, StopWithoutStartIsHarmless) {
  FreenectOptions options;
  options.depth = FreenectDepth::Raw;
  FreenectSource source(options);
  source.stop();
  EXPECT_EQ(source.state(), SourceState::Stopped);
}
