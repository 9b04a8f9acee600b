#pragma once
// MetaImage (ITK/VTK): a text header `.mhd` with a separate `.raw`, or one `.mha` file.
// MetaImage's frame is LPS, like DICOM.
#include <filesystem>

#include "core/io/volume.hpp"

namespace colonflat {

/// Reads a `.mhd` (data in the file named by ElementDataFile, relative to the header) or a `.mha`
/// (ElementDataFile = LOCAL). Supports NDims 3, MET_UCHAR/CHAR/SHORT/USHORT/INT/UINT/FLOAT/DOUBLE,
/// BinaryDataByteOrderMSB, CompressedData (zlib), HeaderSize, Offset/Origin/Position and
/// TransformMatrix/Rotation/Orientation. Values are rounded to int16 HU.
/// Throws InvalidInputError (missing or inconsistent keys, truncated data, ...) or IoError.
Volume read_metaimage(const std::filesystem::path& path, const VolumeLimits& limits = {});

/// Writes `volume` as MET_SHORT: `.mha` inline, or `.mhd` plus `<stem>.raw` beside it;
/// `compressed` selects zlib CompressedData. Atomic per file. Throws IoError.
void write_metaimage(const Volume& volume, const std::filesystem::path& path, bool compressed = false);

}  // namespace colonflat
