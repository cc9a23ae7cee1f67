// SupervisedSource with a fake device: state changes, loss detection, reconnect with backoff.

#include "baxter_guard/io/supervised_source.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <deque>
#include <vector>

using namespace baxter_guard::io;
using namespace std::chrono_literals;

namespace {

/// Pushes a 4×3 frame every 5 ms from its own thread until `frames` were sent (then goes silent)
/// or it is destroyed; `running()` reports `stopped_by_itself` after the last frame.
class FakeStream : public DeviceStream {
 public:
  FakeStream(LatestFrame& sink, int frames, bool stops_by_itself) : stops_by_itself_(stops_by_itself) {
    thread_ = std::thread([this, &sink, frames] {
      const std::vector<std::uint16_t> depth(12, 1000);
      for (int i = 0; i < frames && !closing_; ++i) {
        sink.push(depth.data(), 4, 3, 0.0);
        std::this_thread::sleep_for(5ms);
      }
      finished_ = true;
    });
  }
  ~FakeStream() override {
    closing_ = true;
    thread_.join();
  }
  bool running() const override { return !(stops_by_itself_ && finished_); }

 private:
  bool stops_by_itself_;
  std::atomic<bool> closing_{false};
  std::atomic<bool> finished_{false};
  std::thread thread_;
};

/// An opener that plays a script: a positive entry opens a stream of that many frames, 0 fails.
struct ScriptedOpener {
  explicit ScriptedOpener(std::deque<int> steps, bool stops = false)
      : script(std::move(steps)), stops_by_itself(stops) {}

  std::deque<int> script;
  bool stops_by_itself;
  std::vector<std::chrono::steady_clock::time_point> attempts;
  std::mutex mutex;

  DeviceOpener opener() {
    return [this](LatestFrame& sink) -> std::unique_ptr<DeviceStream> {
      const std::lock_guard<std::mutex> lock(mutex);
      attempts.push_back(std::chrono::steady_clock::now());
      const int frames = script.empty() ? 0 : script.front();
      if (!script.empty()) script.pop_front();
      if (frames == 0) throw DeviceError("fake device: unplugged");
      return std::make_unique<FakeStream>(sink, frames, stops_by_itself);
    };
  }
};

/// Records state changes from any thread.
struct StateLog {
  std::mutex mutex;
  std::vector<SourceState> states;
  std::vector<std::string> reasons;

  SupervisedSource::StateCallback callback() {
    return [this](SourceState s, const std::string& why) {
      const std::lock_guard<std::mutex> lock(mutex);
      states.push_back(s);
      reasons.push_back(why);
    };
  }
  std::vector<SourceState> snapshot() {
    const std::lock_guard<std::mutex> lock(mutex);
    return states;
  }
};

SupervisorOptions fastOptions() {
  SupervisorOptions o;
  o.lost_after_s = 0.1;
  o.backoff_initial_s = 0.02;
  o.backoff_max_s = 0.08;
  o.poll_s = 0.005;
  return o;
}

/// Polls `done` for up to 5 s.
template <typename Done>
bool eventually(Done done) {
  for (int i = 0; i < 1000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

using S = SourceState;

}  // namespace

TEST(SupervisedSource, FailedFirstOpenThrowsAndStaysStopped) {
  ScriptedOpener device({0});
  StateLog log;
  SupervisedSource source(device.opener(), fastOptions(), log.callback());
  EXPECT_THROW(source.start(), DeviceError);
  EXPECT_EQ(source.state(), S::Stopped);
  EXPECT_EQ(log.snapshot(), (std::vector<S>{S::Connecting, S::Stopped}));
  EXPECT_EQ(log.reasons.back(), "fake device: unplugged");
}

TEST(SupervisedSource, StreamsThenReconnectsWithBackoffAfterSilence) {
  ScriptedOpener device({20, 0, 0, 0, 1000});
  StateLog log;
  SupervisedSource source(device.opener(), fastOptions(), log.callback());
  source.start();
  DepthFrame frame;
  ASSERT_TRUE(source.wait(frame, 5.0));
  EXPECT_EQ(frame.width, 4);
  ASSERT_TRUE(eventually([&] { return source.stats().reconnects == 1 && source.state() == S::Streaming; }));
  source.stop();
  EXPECT_EQ(log.snapshot(), (std::vector<S>{S::Connecting, S::Streaming, S::Lost, S::Connecting, S::Lost, S::Connecting,
                                            S::Lost, S::Connecting, S::Lost, S::Connecting, S::Streaming, S::Stopped}));
  EXPECT_NE(log.reasons[2].find("no frame for"), std::string::npos) << log.reasons[2];
  EXPECT_NE(log.reasons[4].find("fake device: unplugged; retrying in"), std::string::npos) << log.reasons[4];
  ASSERT_EQ(device.attempts.size(), 5u);
  std::vector<double> gaps;  // between failed attempts: 0.04, then 0.08 (capped) after the 0.02 first retry
  for (std::size_t i = 2; i < device.attempts.size(); ++i)
    gaps.push_back(std::chrono::duration<double>(device.attempts[i] - device.attempts[i - 1]).count());
  EXPECT_GE(gaps[0], 0.04);
  EXPECT_GE(gaps[1], 0.08);
  EXPECT_GE(gaps[2], 0.08);
  EXPECT_LT(gaps[2], 0.5) << "backoff is capped at backoff_max_s";
}

TEST(SupervisedSource, DeviceStoppingByItselfIsALoss) {
  ScriptedOpener device({3, 1000}, /*stops=*/true);
  StateLog log;
  SupervisedSource source(device.opener(), fastOptions(), log.callback());
  source.start();
  ASSERT_TRUE(eventually([&] { return source.stats().reconnects == 1; }));
  source.stop();
  const auto states = log.snapshot();
  const auto lost = std::find(states.begin(), states.end(), S::Lost) - states.begin();
  ASSERT_LT(lost, static_cast<std::ptrdiff_t>(states.size()));
  EXPECT_EQ(log.reasons[lost].rfind("device stopped", 0), 0u) << log.reasons[lost];
}

TEST(SupervisedSource, StopDuringBackoffReturnsPromptly) {
  ScriptedOpener device({1});
  SupervisorOptions options = fastOptions();
  options.backoff_initial_s = options.backoff_max_s = 30.0;
  SupervisedSource source(device.opener(), options, {});
  source.start();
  ASSERT_TRUE(eventually([&] { return source.state() == S::Lost; }));
  const auto t0 = std::chrono::steady_clock::now();
  source.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(source.state(), S::Stopped);
}

TEST(SupervisedSource, RejectsInconsistentOptions) {
  SupervisorOptions options;
  options.backoff_max_s = 0.1;
  EXPECT_THROW(SupervisedSource({}, options, {}), std::invalid_argument);
}
