#pragma once
// A DICOM SR file read back with DCMTK's dcmsr into a plain tree, so tests can compare what a PACS
// and a clinician's system would read with what was annotated.
#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmsr/dsrdoc.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace colonflat::testing {

struct ReadSrItem {
  std::string value_type;  ///< "CONTAINER", "TEXT", "CODE", "NUM", "IMAGE"
  std::string concept_code, concept_scheme;
  std::string text;                    ///< TEXT
  std::string code, code_scheme;       ///< CODE
  std::optional<double> number;        ///< NUM
  std::string unit;                    ///< NUM: the UCUM code
  std::string image_sop_instance_uid;  ///< IMAGE
  std::vector<ReadSrItem> children;

  /// The children whose concept is (code, scheme).
  [[nodiscard]] std::vector<const ReadSrItem*> all(const std::string& c,
                                                   const std::string& scheme) const {
    std::vector<const ReadSrItem*> found;
    for (const ReadSrItem& child : children)
      if (child.concept_code == c && child.concept_scheme == scheme) found.push_back(&child);
    return found;
  }
  /// The one child with that concept; nullptr when there is none.
  [[nodiscard]] const ReadSrItem* one(const std::string& c, const std::string& scheme) const {
    const auto found = all(c, scheme);
    return found.size() == 1 ? found.front() : nullptr;
  }
};

inline ReadSrItem read_sr_node(DSRDocumentTree& tree) {
  ReadSrItem item;
  {
    const DSRContentItem& node = tree.getCurrentContentItem();
    item.value_type = DSRTypes::valueTypeToDefinedTerm(node.getValueType());
    item.concept_code = node.getConceptName().getCodeValue().c_str();
    item.concept_scheme = node.getConceptName().getCodingSchemeDesignator().c_str();
    switch (node.getValueType()) {
      case DSRTypes::VT_Text:
        item.text = node.getStringValue().c_str();
        break;
      case DSRTypes::VT_Code:
        item.code = node.getCodeValue().getCodeValue().c_str();
        item.code_scheme = node.getCodeValue().getCodingSchemeDesignator().c_str();
        break;
      case DSRTypes::VT_Num:
        item.number = std::stod(node.getNumericValue().getNumericValue().c_str());
        item.unit = node.getNumericValue().getMeasurementUnit().getCodeValue().c_str();
        break;
      case DSRTypes::VT_Image:
        item.image_sop_instance_uid = node.getImageReference().getSOPInstanceUID().c_str();
        break;
      default:
        break;
    }
  }
  if (tree.goDown() > 0) {
    do item.children.push_back(read_sr_node(tree));
    while (tree.gotoNext() > 0);
    tree.goUp();
  }
  return item;
}

/// The content tree of the SR in `file` (its root: the document title and everything below).
inline ReadSrItem read_structured_report(const std::filesystem::path& file) {
  DcmFileFormat ff;
  if (ff.loadFile(file.c_str()).bad()) throw std::runtime_error("cannot read " + file.string());
  DSRDocument doc;
  if (doc.read(*ff.getDataset()).bad())
    throw std::runtime_error(file.string() + " is not an SR DCMTK reads");
  DSRDocumentTree& tree = doc.getTree();
  if (tree.gotoRoot() == 0) throw std::runtime_error(file.string() + " has no content");
  return read_sr_node(tree);
}

}  // namespace colonflat::testing
