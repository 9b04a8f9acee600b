#pragma once
// The service's REST resources, one file each: each mount function adds its routes to the
// server and translates HTTP to calls on the ServiceContext and core/; errors are thrown
// (problem.hpp) and become problem+json in the service's exception handler.
#include "server/http/service_context.hpp"

// After every Eigen header: httplib.h brings <resolv.h>, whose _res macro breaks Eigen.
#include <httplib.h>

namespace colonflat::server {

/// A study's resources: /api/v1/studies/{16 hex digits}.
inline constexpr const char* kStudyRoute = R"(/api/v1/studies/([0-9a-f]{16}))";

/// /healthz, /readyz, /metrics: for load balancers and Prometheus, without a token.
void mount_operation_routes(httplib::Server& http, ServiceContext& c);
/// Studies: list, create (upload, import, PACS), record, events, cancel, re-flatten, delete, and
/// the study's own files (study.json, centerline, meshes).
void mount_study_routes(httplib::Server& http, ServiceContext& c);
/// IIIF Image API 3.0 and the XYZ pyramid: the same tiles, the same cache.
void mount_iiif_routes(httplib::Server& http, ServiceContext& c);
/// The views linked to a point (u, v) of the flattened image (map, 3D, MPR, overview), the way
/// back from 3D (locate) and the ruler.
void mount_view_routes(httplib::Server& http, ServiceContext& c);
/// Findings: annotations with their wall point and size.
void mount_annotation_routes(httplib::Server& http, ServiceContext& c);
/// The findings report: the typed report (findings, C-RADS, what is not shown) as JSON.
void mount_report_routes(httplib::Server& http, ServiceContext& c);
/// Exams: the series of one StudyInstanceUID, their pairs' registrations (with events) and the
/// corresponding point of another series.
void mount_exam_routes(httplib::Server& http, ServiceContext& c);
/// The PACS: exports as jobs (with events) and series search on a configured DICOMweb server.
void mount_dicomweb_routes(httplib::Server& http, ServiceContext& c);

}  // namespace colonflat::server
