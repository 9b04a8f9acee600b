#pragma once
// What every study directory holds whichever input it came from (a CT, or a mesh from another
// tool): study.json's document, centerline.json, the stage clock, the atomic publication.
#include <chrono>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

#include "core/study/precompute.hpp"
#include "core/study/study_document.hpp"

namespace colonflat::study_detail {

// Times each stage and records it under its name, in order.
class StageClock {
 public:
  explicit StageClock(PrecomputeResult& result) : result_(result) {}
  template <typename F>
  auto run(const std::string& stage, F&& work) {
    const auto start = std::chrono::steady_clock::now();
    auto record = [&] {
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      for (auto& [name, total] : result_.timings_s)
        if (name == stage) return void(total += s);
      result_.timings_s.emplace_back(stage, s);
    };
    if constexpr (std::is_void_v<decltype(work())>) {
      work();
      record();
    } else {
      auto value = work();
      record();
      return value;
    }
  }

 private:
  PrecomputeResult& result_;
};

/// study.json's document: `input` describes where the study came from; the segments, their
/// maps, handles, timings and warnings come from `result`. A flattened segment's files are
/// annulus-<id>.ply and flat-<id>.ply.
StudyDocument study_document(const PrecomputeResult& result, StudyInput input);

/// centerline.json (format colonflat-centerline/1): the flattened segments' centerlines.
nlohmann::json centerlines_json(const PrecomputeResult& result);

/// Calls `write(staging)` to fill a fresh directory next to `study_dir`, then renames it onto
/// `study_dir`: the study appears complete or not at all. Throws IoError, or what `write` throws
/// (the staging directory is removed).
void publish_study(const std::filesystem::path& study_dir,
                   const std::function<void(const std::filesystem::path& staging)>& write);

}  // namespace colonflat::study_detail
