#include "server/dicomweb/dicom_json.hpp"

namespace colonflat::server {
using nlohmann::json;

namespace {
// The first value of attribute `tag` of `dataset`, null if it has none.
json first_value(const json& dataset, const char* tag) {
  if (!dataset.is_object() || !dataset.contains(tag)) return json();
  const json& attribute = dataset[tag];
  if (!attribute.is_object() || !attribute.contains("Value")) return json();
  const json& values = attribute["Value"];
  return values.is_array() && !values.empty() ? values[0] : json();
}
}  // namespace

json stow_summary(const json& reply) {
  const auto sequence = [&](const char* tag) {
    json out = json::array();
    if (!reply.is_object() || !reply.contains(tag) || !reply[tag].is_object() ||
        !reply[tag].contains("Value") || !reply[tag]["Value"].is_array())
      return out;
    for (const json& item : reply[tag]["Value"])
      out.push_back({{"sop_class_uid", first_value(item, "00081150")},
                     {"sop_instance_uid", first_value(item, "00081155")},
                     {"retrieve_url", first_value(item, "00081190")},
                     {"failure_reason", first_value(item, "00081197")}});
    return out;
  };
  return {{"stored", sequence("00081199")}, {"failed", sequence("00081198")}};
}

json series_summary(const json& dataset) {
  return {{"study_uid", first_value(dataset, "0020000D")},
          {"series_uid", first_value(dataset, "0020000E")},
          {"modality", first_value(dataset, "00080060")},
          {"description", first_value(dataset, "0008103E")},
          {"series_number", first_value(dataset, "00200011")},
          {"instances", first_value(dataset, "00201209")},
          {"study_date", first_value(dataset, "00080020")},
          {"study_description", first_value(dataset, "00081030")}};
}

}  // namespace colonflat::server
