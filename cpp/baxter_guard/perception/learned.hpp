#pragma once
// When a sphere (or a direction bin of one) counts as learned: its radius and envelope are trusted by
// the guard's rules (release, absorb, the envelope's update while still) once updated often enough.

#include <cstdint>

namespace baxter_guard {

/// Learned after at least `learned_updates` updates, and never before the first.
inline bool isLearned(std::int32_t updates, int learned_updates) { return updates > 0 && updates >= learned_updates; }

}  // namespace baxter_guard
