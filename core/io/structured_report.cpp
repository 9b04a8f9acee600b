#include "core/io/structured_report.hpp"

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdict.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmsr/dsrdoc.h>

#include <cmath>
#include <cstdio>

#include "core/common/errors.hpp"
#include "core/io/derived_instance.hpp"
#include "core/io/dicom.hpp"

namespace colonflat {
namespace fs = std::filesystem;

SrItem SrItem::container(SrCode name, std::vector<SrItem> children) {
  SrItem item;
  item.type = Type::kContainer;
  item.name = std::move(name);
  item.children = std::move(children);
  return item;
}

SrItem SrItem::text_item(SrCode name, std::string value) {
  SrItem item;
  item.type = Type::kText;
  item.name = std::move(name);
  item.text = std::move(value);
  return item;
}

SrItem SrItem::code_item(SrCode name, SrCode value) {
  SrItem item;
  item.type = Type::kCode;
  item.name = std::move(name);
  item.code = std::move(value);
  return item;
}

SrItem SrItem::num_item(SrCode name, double value, SrCode unit) {
  SrItem item;
  item.type = Type::kNum;
  item.name = std::move(name);
  item.number = value;
  item.unit = std::move(unit);
  return item;
}

SrItem SrItem::image_item(SrCode name, std::string sop_class_uid, std::string series_instance_uid,
                          std::string sop_instance_uid) {
  SrItem item;
  item.type = Type::kImage;
  item.name = std::move(name);
  item.sop_class_uid = std::move(sop_class_uid);
  item.series_instance_uid = std::move(series_instance_uid);
  item.sop_instance_uid = std::move(sop_instance_uid);
  return item;
}

namespace {

constexpr const char* kWhere = "write_structured_report: ";

void check_code(const SrCode& c, const char* what) {
  if (c.value.empty() || c.scheme.empty() || c.meaning.empty())
    throw InvalidInputError(std::string(kWhere) + what + " (" + c.value + ", " + c.scheme + ", '" +
                            c.meaning + "') needs a value, a scheme and a meaning");
}

// Every item checked before DCMTK sees it, so a caller's mistake is named as such.
void check_item(const SrItem& item) {
  check_code(item.name, "a name name");
  switch (item.type) {
    case SrItem::Type::kContainer:
      break;
    case SrItem::Type::kText:
      if (item.text.empty())
        throw InvalidInputError(std::string(kWhere) + "the text of '" + item.name.meaning +
                                "' is empty");
      break;
    case SrItem::Type::kCode:
      check_code(item.code, "a coded value");
      break;
    case SrItem::Type::kNum:
      if (!std::isfinite(item.number))
        throw InvalidInputError(std::string(kWhere) + "'" + item.name.meaning +
                                "' is not a finite number");
      check_code(item.unit, "a unit");
      break;
    case SrItem::Type::kImage:
      if (!valid_dicom_uid(item.sop_class_uid) || !valid_dicom_uid(item.series_instance_uid) ||
          !valid_dicom_uid(item.sop_instance_uid))
        throw InvalidInputError(std::string(kWhere) + "the image of '" + item.name.meaning +
                                "' needs valid SOP class, series and instance UIDs");
      break;
  }
  for (const SrItem& child : item.children) check_item(child);
}

DSRCodedEntryValue coded(const SrCode& c) {
  return DSRCodedEntryValue(c.value.c_str(), c.scheme.c_str(), c.meaning.c_str());
}

DSRTypes::E_ValueType value_type(SrItem::Type type) {
  switch (type) {
    case SrItem::Type::kContainer:
      return DSRTypes::VT_Container;
    case SrItem::Type::kText:
      return DSRTypes::VT_Text;
    case SrItem::Type::kCode:
      return DSRTypes::VT_Code;
    case SrItem::Type::kNum:
      return DSRTypes::VT_Num;
    case SrItem::Type::kImage:
      return DSRTypes::VT_Image;
  }
  return DSRTypes::VT_invalid;
}

// DS holds 16 characters: ten significant digits are more than any measurement here has.
std::string decimal_string(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", value);
  return text;
}

void require(const OFCondition& status, const SrItem& item) {
  if (status.bad())
    throw IoError(std::string(kWhere) + "DCMTK refuses '" + item.name.meaning +
                  "': " + status.text());
}

// Sets the item at the tree's cursor to `item`'s name name and value.
void set_value(DSRDocumentTree& tree, const SrItem& item) {
  DSRContentItem& node = tree.getCurrentContentItem();
  require(node.setConceptName(coded(item.name)), item);
  switch (item.type) {
    case SrItem::Type::kContainer:
      break;
    case SrItem::Type::kText:
      require(node.setStringValue(item.text.c_str()), item);
      break;
    case SrItem::Type::kCode:
      require(node.setCodeValue(coded(item.code)), item);
      break;
    case SrItem::Type::kNum:
      require(node.setNumericValue(DSRNumericMeasurementValue(decimal_string(item.number).c_str(),
                                                              coded(item.unit))),
              item);
      break;
    case SrItem::Type::kImage:
      require(node.setImageReference(DSRImageReferenceValue(item.sop_class_uid.c_str(),
                                                            item.sop_instance_uid.c_str())),
              item);
      break;
  }
}

// Adds `parent`'s children below the cursor (which is at `parent`), depth first; the cursor ends
// at the last child.
void add_children(DSRDocumentTree& tree, const SrItem& parent) {
  const DSRTypes::E_RelationshipType relation =
      parent.type == SrItem::Type::kContainer ? DSRTypes::RT_contains : DSRTypes::RT_hasProperties;
  DSRTypes::E_AddMode mode = DSRTypes::AM_belowCurrent;
  for (const SrItem& child : parent.children) {
    if (tree.addContentItem(relation, value_type(child.type), mode) == 0)
      throw IoError(std::string(kWhere) + "Comprehensive SR cannot hold '" + child.name.meaning +
                    "' under '" + parent.name.meaning + "'");
    mode = DSRTypes::AM_afterCurrent;
    set_value(tree, child);
    if (!child.children.empty()) {
      add_children(tree, child);
      tree.goUp();
    }
  }
}

void list_evidence(DSRDocument& doc, const SrItem& item, const std::string& study_uid) {
  if (item.type == SrItem::Type::kImage)
    require(doc.getCurrentRequestedProcedureEvidence().addItem(
                study_uid.c_str(), item.series_instance_uid.c_str(), item.sop_class_uid.c_str(),
                item.sop_instance_uid.c_str()),
            item);
  for (const SrItem& child : item.children) list_evidence(doc, child, study_uid);
}

bool ascii(const std::string& text) {
  for (unsigned char c : text)
    if (c >= 0x80) return false;
  return true;
}

bool tree_is_ascii(const SrItem& item) {
  if (!ascii(item.text) || !ascii(item.name.meaning) || !ascii(item.code.meaning)) return false;
  for (const SrItem& child : item.children)
    if (!tree_is_ascii(child)) return false;
  return true;
}

// The SR's text is UTF-8 (the API's JSON); the patient's attributes are bytes in the source's
// character set; one dataset has one. UTF-8 is declared when the source's set is UTF-8 already,
// or is none (ASCII, of which UTF-8 is a superset); otherwise the tree must be ASCII.
SourceStudyAttributes with_character_set(SourceStudyAttributes source, const SrItem& root) {
  if (tree_is_ascii(root) || source.specific_character_set == "ISO_IR 192") return source;
  if (source.specific_character_set.empty() || source.specific_character_set == "ISO_IR 6") {
    source.specific_character_set = "ISO_IR 192";
    return source;
  }
  throw InvalidInputError(std::string(kWhere) + "the source study's character set '" +
                          source.specific_character_set +
                          "' cannot hold the report's non-ASCII text");
}

}  // namespace

std::string write_structured_report(const SrItem& root, const SourceStudyAttributes& source,
                                    const StructuredReportInstance& instance,
                                    const fs::path& file) {
  if (!dcmDataDict.isDictionaryLoaded())
    throw IoError("DCMTK data dictionary is not loaded (set DCMDICTPATH to the path of dicom.dic)");
  if (root.type != SrItem::Type::kContainer)
    throw InvalidInputError(std::string(kWhere) + "the root of a report is a CONTAINER");
  check_item(root);
  if (!valid_dicom_uid(source.study_instance_uid))
    throw InvalidInputError(std::string(kWhere) + "the source has no valid StudyInstanceUID");
  if (!valid_dicom_uid(instance.series_instance_uid))
    throw InvalidInputError(std::string(kWhere) + "series UID '" + instance.series_instance_uid +
                            "' is not a valid DICOM UID");
  const SourceStudyAttributes study = with_character_set(source, root);

  DSRDocument doc(DSRTypes::DT_ComprehensiveSR);
  if (doc.createNewSeriesInStudy(study.study_instance_uid.c_str()).bad())
    throw IoError(std::string(kWhere) + "DCMTK refuses the study UID");
  doc.setSeriesDescription(fit_lo(instance.series_description).c_str(), OFFalse);
  doc.setSeriesNumber(std::to_string(instance.series_number).c_str());
  doc.setInstanceNumber(std::to_string(instance.instance_number).c_str());
  doc.setManufacturer("colonflat");
  DSRDocumentTree& tree = doc.getTree();
  if (tree.addContentItem(DSRTypes::RT_isRoot, DSRTypes::VT_Container) == 0)
    throw IoError(std::string(kWhere) + "DCMTK cannot start the content tree");
  set_value(tree, root);
  add_children(tree, root);
  list_evidence(doc, root, study.study_instance_uid);
  for (const SrCodingScheme& scheme : instance.private_schemes)
    if (doc.getCodingSchemeIdentification()
            .addItem(scheme.designator.c_str(), "", scheme.name.c_str(), "")
            .bad())
      throw InvalidInputError(std::string(kWhere) + "bad coding scheme designator '" +
                              scheme.designator + "'");
  if (doc.completeDocument().bad())
    throw IoError(std::string(kWhere) + "DCMTK cannot complete the document");

  DcmFileFormat ff;
  DcmDataset& ds = *ff.getDataset();
  if (doc.write(ds).bad()) throw IoError(std::string(kWhere) + "DCMTK cannot encode the document");
  // The Patient and General Study modules as the source stores them, the series the caller's.
  put_source_study_attributes(ds, study);
  if (ds.putAndInsertString(DCM_SeriesInstanceUID, instance.series_instance_uid.c_str()).bad())
    throw IoError(std::string(kWhere) + "cannot set the SeriesInstanceUID");
  OFString sop;
  ds.findAndGetOFString(DCM_SOPInstanceUID, sop);
  save_dicom_file(ff, file);
  return sop.c_str();
}

}  // namespace colonflat
