#pragma once
// The findings as the report page of a DICOM export lists them: a line per finding, then what
// no image shows.
#include <string>
#include <vector>

#include "core/study/colon_anatomy.hpp"
#include "core/study/colon_layout.hpp"
#include "server/store/study_store.hpp"

namespace colonflat::server {

/// "colonflat findings: N", then one line per annotation (its JSON body as annotation_body
/// wrote it): label, size, the anatomical region and the distance from the anal verge in cm —
/// "1. polyp, 8 mm, sigmoid, 28 cm from the anal verge (segment 1, flat u 12, v 340 mm), by dr" —
/// the region looked up in `anatomy` at the finding's colon_mm (left out where the anatomy is
/// undecided, with a line saying so); then each collapsed gap and each segment not flattened.
/// A body that is not a JSON object is skipped.
std::vector<std::string> findings_lines(const std::vector<AnnotationRecord>& annotations,
                                        const ColonLayout& layout, const ColonAnatomy& anatomy);

}  // namespace colonflat::server
