#pragma once
// Typed exceptions thrown by core/. Every message says what is wrong, where
// (file, tag, slice, field) and why, so the CLI and the API can pass it on as is.
#include <stdexcept>
#include <string>

namespace colonflat {

/// Base of every error colonflat raises on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The input data is malformed, inconsistent or unsupported (a user's or a PACS's fault).
class InvalidInputError : public Error {
 public:
  using Error::Error;
};

/// A file or directory could not be read or written (permissions, disk full, missing).
class IoError : public Error {
 public:
  using Error::Error;
};

/// A mesh or segmentation does not have the topology an algorithm requires.
class TopologyError : public Error {
 public:
  using Error::Error;
};

/// A numerical solve failed (factorization breakdown, non-convergence).
class SolverError : public Error {
 public:
  using Error::Error;
};

}  // namespace colonflat
