// FreenectSource in raw mode through Debian's fakenect (a drop-in libfreenect replaying a dump; ctest
// runs this executable with LD_LIBRARY_PATH at <libdir>/fakenect): every frame arrives converted by
// KinectRawModel, and the end of the dump is a lost device.

#include "baxter_guard/io/freenect_source.hpp"
#include "baxter_guard/io/kinect_raw.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using baxter_guard::io::DepthFrame;
using baxter_guard::io::FreenectDepth;
using baxter_guard::io::FreenectOptions;
using baxter_guard::io::FreenectSource;
using baxter_guard::io::KinectRawModel;
using baxter_guard::io::SourceState;

namespace {

constexpr int kWidth = 640, kHeight = 480, kFrames = 4;

/// Frame i of the dump: a ramp of raw values across the row, some no-reading and out-of-range pixels.
std::vector<std::uint16_t> rawFrame(int i) {
  std::vector<std::uint16_t> raw(static_cast<std::size_t>(kWidth) * kHeight);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      raw[static_cast<std::size_t>(y) * kWidth + x] = static_cast<std::uint16_t>(300 + x + 10 * i);
  raw[0] = KinectRawModel::kNoReading;
  raw[1] = 1100;  // beyond the inverse-depth line's zero
  return raw;
}

/// A dump as fakenect-record writes it: INDEX.txt and d-<time>-<timestamp>.pgm files, each a one-line
/// PGM header followed by the host-order 11-bit values.
fs::path writeDump() {
  const fs::path dir = fs::temp_directory_path() / ("baxter_guard_fakenect_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream index(dir / "INDEX.txt");
  for (int i = 0; i < kFrames; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "d-%f-%u.pgm", 1000.0 + i / 30.0, 100u + static_cast<unsigned>(i));
    std::ofstream pgm(dir / name, std::ios::binary);
    pgm << "P5 640 480 65535\n";
    const auto raw = rawFrame(i);
    pgm.write(reinterpret_cast<const char*>(raw.data()), static_cast<std::streamsize>(raw.size() * 2));
    index << name << "\n";
  }
  return dir;
}

}  // namespace

TEST(FreenectUnderFakenect, FramesArriveConvertedAndTheDumpsEndIsALoss) {
  const fs::path dump = writeDump();
  ::setenv("FAKENECT_PATH", dump.c_str(), 1);
  FreenectOptions options;
  options.depth = FreenectDepth::Raw;
  options.supervisor.lost_after_s = 0.5;
  options.supervisor.backoff_initial_s = 5.0;  // one loss, no reconnect attempts during the test
  std::vector<SourceState> states;
  FreenectSource source(options, [&](SourceState s, const std::string&) { states.push_back(s); });
  source.start();  // streaming once the first frame is in

  const auto& table = KinectRawModel::depthMmTable();
  DepthFrame frame;
  int seen = 0;
  while (source.wait(frame, 1.0)) {
    ASSERT_EQ(frame.width, kWidth);
    ASSERT_EQ(frame.height, kHeight);
    const int i = static_cast<int>(frame.seq) - 1;  // fakenect replays every frame at its recorded pace
    const auto raw = rawFrame(i);
    for (std::size_t p = 0; p < raw.size(); ++p)
      ASSERT_EQ(frame.depth_mm[p], table[raw[p]]) << "frame " << i << " px " << p;
    EXPECT_EQ(frame.depth_mm[0], 0);
    EXPECT_EQ(frame.depth_mm[1], 0);
    EXPECT_EQ(frame.depth_mm[2],
              std::lround(1000.0 * KinectRawModel::depthM(static_cast<std::uint16_t>(302 + 10 * i))));
    ++seen;
  }
  EXPECT_EQ(seen, kFrames);
  EXPECT_EQ(source.stats().dropped, 0u);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (source.state() != SourceState::Lost && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(source.state(), SourceState::Lost);
  source.stop();
  EXPECT_EQ(states, (std::vector<SourceState>{SourceState::Connecting, SourceState::Streaming, SourceState::Lost,
                                              SourceState::Stopped}));
  fs::remove_all(dump);
}
