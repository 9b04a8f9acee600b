#pragma once
// MetaImage (ITK/VTK): a text header `.mhd` with a separate `.raw`, or one `.mha` file.
// MetaImage's frame is LPS, like DICOM.
#include <filesystem>

#include "core/io/volume.hpp"

namespace colonflat {

/// Reads a `.mhd` (data in the file named by ElementDataFile, relative to the header) or a `.mha`
/// (ElementDataFile = LOCAL). Supports NDims 3 (or 4 with a last DimSize of 1), single-channel
/// MET_UCHAR/CHAR/SHORT/USHORT/INT/UINT/FLOAT/DOUBLE, BinaryDataByteOrderMSB/ElementByteOrderMSB,
/// CompressedData (zlib or gzip, CompressedDataSize optional), HeaderSize (bytes to skip; -1: the
/// data ends the file), ElementSpacing (or ElementSize), Offset/Origin/Position and
/// TransformMatrix/Rotation/Orientation (ITK order: the first triple is the direction of axis i).
/// Keys are case-insensitive. Values are rounded and clamped to int16 HU.
/// The geometry is checked against `limits`, and the data's size against the file, before any
/// voxel buffer is allocated; compressed data is never inflated past the size DimSize implies.
/// Throws InvalidInputError (malformed header, missing or inconsistent keys, unsupported
/// ElementType, LIST or pattern data files, truncated or corrupt data, ...) or IoError (a missing
/// or unreadable header or data file).
Volume read_metaimage(const std::filesystem::path& path, const VolumeLimits& limits = {});

/// Writes `volume` as little-endian MET_SHORT: `.mha` inline, or `.mhd` plus `<stem>.raw` (or
/// `<stem>.zraw` when compressed) beside it; `compressed` selects zlib CompressedData. Atomic per
/// file (the data file is written before the header that names it). Throws InvalidInputError for a
/// name not ending in .mha or .mhd or an invalid geometry, IoError when a file cannot be written.
void write_metaimage(const Volume& volume, const std::filesystem::path& path,
                     bool compressed = false);

}  // namespace colonflat
