#pragma once
// The studies open for viewing: each one's scenes and renderer (its GL context and uploads kept),
// at most a configured number, the least recently used closed first. A cold study loads (CT read,
// context, upload: seconds) outside the lock that every tile takes, so other studies' tiles go
// on; concurrent requests for the same study wait for that one load and share its result.
#include <atomic>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "core/render/flat_tiles.hpp"
#include "core/render/renderer.hpp"
#include "core/study/study_scene.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {

/// One flattened segment of an opened study: its image and its renderer (each segment's scene is
/// its own; drawing goes through the service's RenderGate).
struct OpenSegment {
  const StudySegmentView* view = nullptr;  ///< in OpenStudy::view
  std::unique_ptr<render::Renderer> renderer;
  render::FlatImageSize full;  ///< the IIIF image: render::flat_image_size of the rectangle
};

/// One opened study. Its members never change once it is shared.
struct OpenStudy {
  std::shared_ptr<const StudyView> view;
  std::vector<OpenSegment> segments;  ///< the flattened ones, rectum → cecum
  std::string version;                ///< study_content_version: the flattening and the renderer
  /// Every flattened segment's wall in one mesh: the overview shows the whole colon.
  render::Points3f colon_positions;
  render::Faces colon_faces;
  uint64_t last_used = 0;  ///< OpenStudies' clock at the latest request; guarded by it

  /// The segment with this id; NotFound (naming the study's segments) if there is none.
  [[nodiscard]] const OpenSegment& segment(int id) const;
  /// The segment a request names ("segment" query parameter text; empty: the first).
  [[nodiscard]] const OpenSegment& segment_named(const std::string& text) const;
};

class OpenStudies {
 public:
  struct Options {
    render::RendererOptions renderer;
    int max_open = 4;  ///< at least 1
    /// For tests that force an interleaving: called at "loaded" (a study read, not yet kept) and
    /// at "waiting" (a request about to wait for another request's load of the same study).
    std::function<void(std::string_view point, const std::string& id)> hook;
  };
  OpenStudies(const StudyStore& store, Options options);

  /// The study's viewing state, opened on first use. Throws NotFound (no such study), Conflict
  /// (not ready) and what open_study and the renderer throw; a failed load is not kept.
  std::shared_ptr<OpenStudy> get(const std::string& id);
  /// get(id), checked against the content version a URL carries (empty: none): NotFound when
  /// the study has another version now (flattened again, or another renderer).
  std::shared_ptr<OpenStudy> get_at(const std::string& id, const std::string& version);
  /// Drops the study's open state, its summary and any load in progress (whose loader then does
  /// not keep what it read: it may be the old flattening). For a re-flatten or a delete.
  void forget(const std::string& id);
  /// study.json's summary of a ready study (input, rectangle, distortion, segments, timings…),
  /// read once; {"error": …} (not kept, it may heal) when unreadable.
  nlohmann::json summary(const std::string& id);

  [[nodiscard]] size_t count() const;
  [[nodiscard]] uint64_t opened_total() const { return opened_total_; }
  [[nodiscard]] uint64_t closed_total() const { return closed_total_; }

 private:
  // A load in progress: other requests wait on its future; the ticket says which load it is.
  struct Loading {
    std::shared_future<std::shared_ptr<OpenStudy>> study;
    uint64_t ticket = 0;
  };
  std::shared_ptr<OpenStudy> load(const std::string& id);
  bool still_loading(const std::string& id, uint64_t ticket) const;  // needs mutex_
  std::shared_ptr<OpenStudy> make_room();                            // needs mutex_

  const StudyStore& store_;
  Options options_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<OpenStudy>> open_;
  std::map<std::string, Loading> loading_;
  std::map<std::string, nlohmann::json> summaries_;
  uint64_t tickets_ = 0, clock_ = 0;  // guarded by mutex_
  std::atomic<uint64_t> opened_total_{0}, closed_total_{0};
};

}  // namespace colonflat::server
