#pragma once
// What every route of the service works with: the configuration, the store, the study and export
// jobs, the open studies, the exams and their registrations, the render gate, the tile cache and
// the metrics. Routes (server/http/ routes/) only translate HTTP to calls on these and on core/.
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "core/study/findings_report.hpp"
#include "server/dicomweb/dicomweb_client.hpp"
#include "server/http/access.hpp"
#include "server/http/exam_registrations.hpp"
#include "server/http/metrics.hpp"
#include "server/http/open_studies.hpp"
#include "server/http/render_gate.hpp"
#include "server/http/service.hpp"
#include "server/http/tile_cache.hpp"
#include "server/jobs/export_jobs.hpp"
#include "server/jobs/job_runner.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {

struct ServiceContext {
  /// Opens the store, checks every option (InvalidInputError naming the option and what it
  /// accepts) and starts the job workers; recover() then queues what a restart left.
  explicit ServiceContext(ServiceConfig config);

  // Declared in the order they depend on each other: the workers (last) stop first.
  ServiceConfig config;
  StudyStore store;
  std::map<std::string, DicomWebEndpoint> pacs;  // before the jobs: their first stage reads it
  TileCache tiles;
  Metrics metrics;
  AccessPolicy access;
  RenderGate render_gate;  // every draw passes it; encoding and I/O stay outside
  OpenStudies studies;
  ExamRegistrations exams;  // before the jobs: a study that becomes ready queues its pairs here
  JobRunner jobs;
  ExportJobs exports;

  /// Queues the studies a restart left queued or interrupted, and the exams' missing
  /// registrations.
  void recover();
  /// A new study whose input directory `fill` prepares, queued for its job; its record. If
  /// `fill` throws, the study is removed again and the error passes on.
  StudyRecord queue_study(const std::string& input_name,
                          const std::function<void(const std::filesystem::path&)>& fill);
  /// A study record as the API shows it: with study.json's summary when ready.
  nlohmann::json record(const StudyRecord& r);
  /// Drops what the service keeps of a study that changes or goes: its open state, tiles and
  /// registrations.
  void forget(const std::string& id);
  /// The study's findings report from its stored annotations (with their ids) and the open
  /// study's layout: what the report resource, the SC page and the SR all show.
  FindingsReport findings_report_of(const std::string& study_id, const OpenStudy& s) const;
  /// The configured PACS named `name`; NotFound otherwise.
  const DicomWebEndpoint& endpoint_named(const std::string& name) const;

 private:
  // A study's job: its input (retrieved from the PACS first for a PACS study), precomputed.
  void run_study_job(const StudyRecord& r, const ProgressFn& progress);
  // An export's job: the study rendered as Secondary Captures, key images and the SR, sent by
  // STOW-RS.
  nlohmann::json run_export_job(const ExportRecord& job, const ProgressFn& progress);
};

}  // namespace colonflat::server
