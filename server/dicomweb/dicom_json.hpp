#pragma once
// The DICOM JSON model (PS3.18 F.2) of PACS replies, read into the API's own shapes: attributes
// by tag ("0020000E": {"vr": "UI", "Value": [...]}), only the fields the API shows.
#include <nlohmann/json.hpp>

namespace colonflat::server {

/// A STOW-RS reply as the API shows it: {"stored": [...], "failed": [...]}, each item's SOP class
/// and instance UID, retrieve URL and failure reason (null where absent). A reply without the
/// ReferencedSOPSequence (0008,1199) or FailedSOPSequence (0008,1198) gives empty lists.
nlohmann::json stow_summary(const nlohmann::json& reply);

/// A QIDO-RS series dataset as the API lists it: identifiers, description, numbers and dates,
/// never a patient attribute; an absent or empty attribute is null.
nlohmann::json series_summary(const nlohmann::json& dataset);

}  // namespace colonflat::server
