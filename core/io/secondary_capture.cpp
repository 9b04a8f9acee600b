#include "core/io/secondary_capture.hpp"

#include <dcmtk/config/osconfig.h>
#include <dcmtk/dcmdata/dcdeftag.h>
#include <dcmtk/dcmdata/dcdict.h>
#include <dcmtk/dcmdata/dcfilefo.h>
#include <dcmtk/dcmdata/dcuid.h>
#include <dcmtk/dcmdata/dcvrda.h>
#include <dcmtk/dcmdata/dcvrtm.h>

#include "core/common/errors.hpp"
#include "core/io/derived_instance.hpp"
#include "core/io/dicom.hpp"

namespace colonflat {
namespace fs = std::filesystem;

namespace {

void set(DcmItem& ds, const DcmTagKey& key, const std::string& value) {
  if (ds.putAndInsertString(key, value.c_str()).bad())
    throw IoError("write_secondary_capture: cannot set " + std::string(DcmTag(key).getTagName()));
}

void set(DcmItem& ds, const DcmTagKey& key, Uint16 value) {
  if (ds.putAndInsertUint16(key, value).bad())
    throw IoError("write_secondary_capture: cannot set " + std::string(DcmTag(key).getTagName()));
}

void check(const SecondaryCaptureImage& image, const SourceStudyAttributes& source,
           const SecondaryCaptureInstance& instance) {
  if (image.width <= 0 || image.height <= 0 || image.width > 65535 || image.height > 65535)
    throw InvalidInputError("write_secondary_capture: an image of " + std::to_string(image.width) +
                            "x" + std::to_string(image.height) +
                            " pixels cannot be stored (1 to 65535 per side)");
  if (image.rgb.size() != size_t(image.width) * size_t(image.height) * 3)
    throw InvalidInputError("write_secondary_capture: the pixel buffer holds " +
                            std::to_string(image.rgb.size()) + " bytes, not width x height x 3");
  if (!valid_dicom_uid(source.study_instance_uid))
    throw InvalidInputError("write_secondary_capture: the source has no valid StudyInstanceUID");
  if (!valid_dicom_uid(instance.series_instance_uid))
    throw InvalidInputError("write_secondary_capture: series UID '" + instance.series_instance_uid +
                            "' is not a valid DICOM UID");
}

// General Series, General Equipment, SC Equipment, General Image and SOP Common.
void put_instance(DcmItem& ds, const SecondaryCaptureInstance& i, const std::string& sop_uid) {
  OFString date, time;
  DcmDate::getCurrentDate(date);
  DcmTime::getCurrentTime(time);
  set(ds, DCM_SOPClassUID, UID_SecondaryCaptureImageStorage);
  set(ds, DCM_SOPInstanceUID, sop_uid);
  set(ds, DCM_Modality, "OT");
  set(ds, DCM_SeriesInstanceUID, i.series_instance_uid);
  set(ds, DCM_SeriesNumber, std::to_string(i.series_number));
  set(ds, DCM_SeriesDescription, fit_lo(i.series_description));
  // General Series' Laterality is 2C (paired body parts): a rendering of the colon has none to
  // give, and dciodvfy counts it missing unless it is present, empty.
  set(ds, DCM_Laterality, "");
  set(ds, DCM_SeriesDate, date.c_str());
  set(ds, DCM_SeriesTime, time.c_str());
  set(ds, DCM_Manufacturer, "colonflat");
  set(ds, DCM_ConversionType, "WSD");  // workstation: rendered, not digitised
  set(ds, DCM_InstanceNumber, std::to_string(i.instance_number));
  set(ds, DCM_PatientOrientation, "");  // a flattened surface has no patient orientation
  set(ds, DCM_ContentDate, date.c_str());
  set(ds, DCM_ContentTime, time.c_str());
  set(ds, DCM_ImageType, "DERIVED\\SECONDARY");
  set(ds, DCM_BurnedInAnnotation, "NO");
  if (!i.image_comments.empty()) set(ds, DCM_ImageComments, i.image_comments);
  if (!i.derivation_description.empty())
    set(ds, DCM_DerivationDescription, i.derivation_description);
}

void put_pixels(DcmItem& ds, const SecondaryCaptureImage& image) {
  set(ds, DCM_SamplesPerPixel, Uint16{3});
  set(ds, DCM_PhotometricInterpretation, "RGB");
  set(ds, DCM_PlanarConfiguration, Uint16{0});  // R, G, B of each pixel together
  set(ds, DCM_Rows, static_cast<Uint16>(image.height));
  set(ds, DCM_Columns, static_cast<Uint16>(image.width));
  set(ds, DCM_BitsAllocated, Uint16{8});
  set(ds, DCM_BitsStored, Uint16{8});
  set(ds, DCM_HighBit, Uint16{7});
  set(ds, DCM_PixelRepresentation, Uint16{0});
  if (ds.putAndInsertUint8Array(DCM_PixelData, image.rgb.data(),
                                static_cast<unsigned long>(image.rgb.size()))
          .bad())
    throw IoError("write_secondary_capture: cannot set the pixel data");
}

}  // namespace

std::string write_secondary_capture(const SecondaryCaptureImage& image,
                                    const SourceStudyAttributes& source,
                                    const SecondaryCaptureInstance& instance,
                                    const fs::path& file) {
  if (!dcmDataDict.isDictionaryLoaded())
    throw IoError("DCMTK data dictionary is not loaded (set DCMDICTPATH to the path of dicom.dic)");
  check(image, source, instance);
  const std::string sop_uid = new_dicom_uid();
  DcmFileFormat ff;
  DcmDataset& ds = *ff.getDataset();
  put_source_study_attributes(ds, source);
  put_instance(ds, instance, sop_uid);
  put_pixels(ds, image);
  save_dicom_file(ff, file);
  return sop_uid;
}

}  // namespace colonflat
