// validate(PipelineConfig) and validate(Intrinsics): the defaults pass; every value that is not finite or lies
// outside its bounds (limits.hpp, docs/configuration.md) is refused naming the field and the value received.

#include "baxter_guard/perception/config.hpp"
#include "baxter_guard/perception/limits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using namespace baxter_guard;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNan = std::nan("");

/// The message of the std::invalid_argument `check` throws, or "" when it throws nothing.
std::string refusal(const std::function<void()>& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

template <typename Config, typename T>
std::string refusal(T Config::*field, T value, std::function<void(Config&)> also = {}) {
  Config c;
  if (also) also(c);
  c.*field = value;
  return refusal([&] { validate(c); });
}

/// The first double above and below `x`.
double above(double x) { return std::nextafter(x, kInf); }
double below(double x) { return std::nextafter(x, -kInf); }

struct DoubleField {
  const char* name;
  double PipelineConfig::*field;
  double lower, upper;
  bool lower_open, upper_open;
};

const std::vector<DoubleField>& pipelineDoubles() {
  using namespace limits;
  static const std::vector<DoubleField> fields = {
      {"roi_radius_m", &PipelineConfig::roi_radius_m, 0, kMaxRadiusM, true, false},
      {"kmeans_tolerance_m", &PipelineConfig::kmeans_tolerance_m, 0, kMaxKmeansToleranceM, false, false},
      {"robot_threshold_m", &PipelineConfig::robot_threshold_m, 0, kMaxRobotDistanceM, true, false},
      {"sphere_filter", &PipelineConfig::sphere_filter, 0, 1, false, true},
      {"sphere_initial_radius_m", &PipelineConfig::sphere_initial_radius_m, 0, kMaxRobotDistanceM, false, false},
      {"sphere_radius_quantile", &PipelineConfig::sphere_radius_quantile, 0, 1, true, false},
      {"object_radius_m", &PipelineConfig::object_radius_m, 0, kMaxRadiusM, true, false},
      {"obstacle_radius_m", &PipelineConfig::obstacle_radius_m, 0, kMaxRadiusM, true, false},
      {"collision_filter", &PipelineConfig::collision_filter, 0, 1, false, true},
      {"previous_radius_m", &PipelineConfig::previous_radius_m, 0, kMaxRobotDistanceM, true, false},
      {"envelope_quantile", &PipelineConfig::envelope_quantile, 0, 1, true, false},
      {"jump_reset_m", &PipelineConfig::jump_reset_m, 0, kMaxRadiusM, true, false},
      {"object_contact_m", &PipelineConfig::object_contact_m, 0, kMaxRobotDistanceM, true, false},
      {"noise_sigma_a_m", &PipelineConfig::noise_sigma_a_m, 0, kMaxNoiseSigmaAM, false, false},
      {"noise_sigma_b_per_m", &PipelineConfig::noise_sigma_b_per_m, 0, kMaxNoiseSigmaBPerM, false, false},
      {"margin_sigmas", &PipelineConfig::margin_sigmas, 0, kMaxMarginSigmas, false, false},
      {"margin_min_m", &PipelineConfig::margin_min_m, 0, kMaxMarginMinM, false, false},
  };
  return fields;
}

struct IntField {
  const char* name;
  int PipelineConfig::*field;
  int lower, upper;
};

const std::vector<IntField>& pipelineInts() {
  using namespace limits;
  static const std::vector<IntField> fields = {
      {"superpixels", &PipelineConfig::superpixels, 1, kMaxSuperpixels},
      {"kmeans_max_iterations", &PipelineConfig::kmeans_max_iterations, 1, kMaxKmeansIterations},
      {"kmeans_seed_iterations", &PipelineConfig::kmeans_seed_iterations, 1, kMaxKmeansIterations},
      {"sphere_min_points", &PipelineConfig::sphere_min_points, 1, kMaxPoints},
      {"sphere_learned_updates", &PipelineConfig::sphere_learned_updates, 0, kMaxLearnedUpdates},
      {"obstacle_min_points", &PipelineConfig::obstacle_min_points, 1, kMaxPoints},
  };
  return fields;
}

/// A config whose k-means work stays in bounds while `superpixels` or `kmeans_max_iterations` is at its bound.
void oneIteration(PipelineConfig& c) {
  c.kmeans_max_iterations = 1;
  c.superpixels = 1;
}

}  // namespace

TEST(Validate, DefaultsPass) {
  EXPECT_NO_THROW(validate(PipelineConfig{}));
  EXPECT_NO_THROW(validate(Intrinsics{}));
}

TEST(Validate, PipelineDoublesAtTheirBoundsPassAndJustOutsideAreRefusedByName) {
  for (const DoubleField& f : pipelineDoubles()) {
    SCOPED_TRACE(f.name);
    const double inside_lower = f.lower_open ? above(f.lower) : f.lower;
    const double inside_upper = f.upper_open ? below(f.upper) : f.upper;
    EXPECT_EQ(refusal<PipelineConfig>(f.field, inside_lower), "");
    EXPECT_EQ(refusal<PipelineConfig>(f.field, inside_upper), "");
    for (double outside : {f.lower_open ? f.lower : below(f.lower), f.upper_open ? f.upper : above(f.upper), kNan, kInf,
                           -kInf, 50.0, 1e6, -1.0}) {
      const std::string message = refusal<PipelineConfig>(f.field, outside);
      EXPECT_EQ(message.rfind(std::string(f.name) + " = ", 0), 0u) << outside << ": " << message;
    }
  }
}

TEST(Validate, PipelineCountsAtTheirBoundsPassAndJustOutsideAreRefusedByName) {
  for (const IntField& f : pipelineInts()) {
    SCOPED_TRACE(f.name);
    EXPECT_EQ(refusal<PipelineConfig>(f.field, f.lower, oneIteration), "");
    EXPECT_EQ(refusal<PipelineConfig>(f.field, f.upper, oneIteration), "");
    for (int outside :
         {f.lower - 1, f.upper + 1, 100000, std::numeric_limits<int>::max(), -1, std::numeric_limits<int>::min()}) {
      if (outside >= f.lower && outside <= f.upper) continue;
      const std::string message = refusal<PipelineConfig>(f.field, outside, oneIteration);
      EXPECT_EQ(message, std::string(f.name) + " = " + std::to_string(outside) + ": must be in " +
                             (f.lower == 0 ? "[0, " : "[1, ") + std::to_string(f.upper) + "]");
    }
  }
}

TEST(Validate, MessagesNameTheValueReceived) {
  EXPECT_EQ(refusal<PipelineConfig>(&PipelineConfig::roi_radius_m, 50.0), "roi_radius_m = 50: must be in (0, 2]");
  EXPECT_EQ(refusal<PipelineConfig>(&PipelineConfig::roi_radius_m, kNan), "roi_radius_m = nan: must be in (0, 2]");
  EXPECT_EQ(refusal<PipelineConfig>(&PipelineConfig::roi_radius_m, above(2.0)),
            "roi_radius_m = 2.0000000000000004: must be in (0, 2]");
  EXPECT_EQ(refusal<PipelineConfig>(&PipelineConfig::kmeans_tolerance_m, -1e-7),
            "kmeans_tolerance_m = -1e-07: must be in [0, 0.1]");
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::fx, kInf), "fx = inf: must be in (0, 100000]");
}

TEST(Validate, KMeansWorkIsBounded) {
  PipelineConfig c;
  c.superpixels = limits::kMaxSuperpixels;
  c.kmeans_max_iterations = 1;
  EXPECT_NO_THROW(validate(c));
  c.kmeans_max_iterations = 2;
  EXPECT_EQ(refusal([&] { validate(c); }),
            "superpixels x kmeans_max_iterations = 2000: must be at most 1000 (1000 x 2)");
  c.superpixels = 10;
  c.kmeans_max_iterations = limits::kMaxKmeansIterations;
  EXPECT_NO_THROW(validate(c));
  c.superpixels = 11;
  EXPECT_NE(refusal([&] { validate(c); }), "");
  // The seeding frame's iterations are bounded on their own, as in the Python configuration.
  c.superpixels = 30;
  c.kmeans_max_iterations = 10;
  c.kmeans_seed_iterations = limits::kMaxKmeansIterations;
  EXPECT_NO_THROW(validate(c));
}

TEST(Validate, EnumsOutsideTheirValuesAreRefused) {
  PipelineConfig c;
  c.method = static_cast<Method>(3);
  EXPECT_EQ(refusal([&] { validate(c); }).rfind("method = 3: ", 0), 0u);
  c = PipelineConfig{};
  c.stages = static_cast<Stages>(-1);
  EXPECT_EQ(refusal([&] { validate(c); }).rfind("stages = -1: ", 0), 0u);
}

TEST(Validate, IntrinsicsBounds) {
  using namespace limits;
  struct Case {
    const char* name;
    double Intrinsics::*field;
    double lower, upper;
    bool lower_open;
  };
  const std::vector<Case> doubles = {
      {"fx", &Intrinsics::fx, 0, kMaxFocalPx, true},
      {"fy", &Intrinsics::fy, 0, kMaxFocalPx, true},
      {"cx", &Intrinsics::cx, 0, kMaxImagePx, false},
      {"cy", &Intrinsics::cy, 0, kMaxImagePx, false},
      {"depth_unit_m", &Intrinsics::depth_unit_m, 0, kMaxDepthUnitM, true},
  };
  for (const Case& f : doubles) {
    SCOPED_TRACE(f.name);
    EXPECT_EQ(refusal<Intrinsics>(f.field, f.lower_open ? above(f.lower) : f.lower), "");
    EXPECT_EQ(refusal<Intrinsics>(f.field, f.upper), "");
    for (double outside : {f.lower_open ? f.lower : below(f.lower), above(f.upper), kNan, kInf, -kInf}) {
      const std::string message = refusal<Intrinsics>(f.field, outside);
      EXPECT_EQ(message.rfind(std::string(f.name) + " = ", 0), 0u) << outside << ": " << message;
    }
  }
  for (auto [name, field] : {std::pair{"width", &Intrinsics::width}, std::pair{"height", &Intrinsics::height}}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(refusal<Intrinsics>(field, 1), "");
    EXPECT_EQ(refusal<Intrinsics>(field, kMaxImagePx), "");
    for (int outside : {0, -1, kMaxImagePx + 1, std::numeric_limits<int>::max()})
      EXPECT_EQ(refusal<Intrinsics>(field, outside),
                std::string(name) + " = " + std::to_string(outside) + ": must be in (0, 8192]");
  }
}

TEST(Validate, DepthRange) {
  using limits::kMaxDepthM;
  const auto withMin = [](double min_depth) { return [=](Intrinsics& i) { i.min_depth_m = min_depth; }; };
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, kMaxDepthM), "");
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, above(kMaxDepthM)).rfind("max_depth_m = ", 0), 0u);
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, kInf), "max_depth_m = inf: must be in (0, 10]");
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, kNan).rfind("max_depth_m = nan", 0), 0u);
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::min_depth_m, 0.0), "");
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::min_depth_m, below(0.0)).rfind("min_depth_m = ", 0), 0u);
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::min_depth_m, kNan).rfind("min_depth_m = nan", 0), 0u);
  // min_depth_m below max_depth_m: at the upper bound of the range only a min just below it passes.
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, kMaxDepthM, withMin(below(kMaxDepthM))), "");
  EXPECT_EQ(refusal<Intrinsics>(&Intrinsics::max_depth_m, 2.0, withMin(2.0)),
            "max_depth_m = 2: must be > min_depth_m (2)");
  EXPECT_EQ(
      refusal<Intrinsics>(&Intrinsics::min_depth_m, kMaxDepthM).rfind("max_depth_m = 4: must be > min_depth_m", 0), 0u);
}
