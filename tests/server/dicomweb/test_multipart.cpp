// multipart/related parsing and building (the WADO-RS and STOW-RS bodies): boundaries from the
// Content-Type, CRLF and bare-LF bodies, binary parts, truncation, and random bytes; endpoints.
#include <gtest/gtest.h>

#include <random>

#include "core/common/errors.hpp"
#include "server/dicomweb/dicomweb_client.hpp"
#include "server/dicomweb/multipart.hpp"

namespace colonflat::server {
namespace {

TEST(MultipartBoundary, QuotedOrNotInAnyParameterOrder) {
  EXPECT_EQ(multipart_boundary("multipart/related; type=\"application/dicom\"; boundary=abc123"),
            "abc123");
  EXPECT_EQ(multipart_boundary("Multipart/Related;boundary=\"a b;c\";type=application/dicom"),
            "a b;c");
  EXPECT_EQ(multipart_boundary("multipart/related; BOUNDARY = xyz ; type=x"), "xyz");
  EXPECT_THROW(multipart_boundary("application/dicom"), InvalidInputError);
  EXPECT_THROW(multipart_boundary("multipart/related; type=\"application/dicom\""),
               InvalidInputError);
  EXPECT_THROW(multipart_boundary("multipart/related; boundary=\"unterminated"), InvalidInputError);
  EXPECT_THROW(multipart_boundary("multipart/related; boundary=" + std::string(71, 'x')),
               InvalidInputError);
}

TEST(Multipart, RoundTripsBinaryPartsWithCrlfInside) {
  const std::string a("DICM\r\n--not-the-boundary\0\r\n\r\nbinary", 35), b, c(5000, '\xff');
  const std::string boundary = make_boundary();
  // parse_multipart's views point into its argument, which must outlive them.
  const std::string body =
      "preamble\r\n" + build_multipart({a, b, c}, "application/dicom", boundary) + "epilogue";
  const auto parts = parse_multipart(body, boundary);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0].body, a);
  EXPECT_EQ(parts[1].body, b);
  EXPECT_EQ(parts[2].body, c);
  EXPECT_EQ(parts[0].headers.at("content-type"), "application/dicom");
}

TEST(Multipart, AcceptsBareLineFeedsAndPartsWithoutHeaders) {
  const std::string body =
      "--b\nContent-Type: application/dicom\nX-Extra: 1\n\nfirst\n--b\n\nsecond\n--b--\n";
  const auto parts = parse_multipart(body, "b");
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].body, "first");
  EXPECT_EQ(parts[0].headers.at("x-extra"), "1");
  EXPECT_EQ(parts[1].body, "second");
  EXPECT_TRUE(parts[1].headers.empty());
}

TEST(Multipart, ALongerBoundaryIsNotADelimiter) {
  const std::string body = "--b\r\n\r\none\r\n--bb\r\nstill one\r\n--b--";
  const auto parts = parse_multipart(body, "b");
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].body, "one\r\n--bb\r\nstill one");
}

TEST(Multipart, TruncatedOrBoundarylessBodiesAreErrorsNamingThePart) {
  EXPECT_THROW(parse_multipart("no delimiter at all", "b"), InvalidInputError);
  try {
    parse_multipart("--b\r\n\r\nfirst\r\n--b\r\n\r\nsecond, cut off", "b");
    FAIL() << "a truncated body was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("part 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_multipart("--b\r\nContent-Type: x\r\n--b--", "b"), InvalidInputError);
  EXPECT_EQ(parse_multipart("--b--", "b").size(), 0u);
}

TEST(Multipart, TheBoundaryInsideAPartIsRefusedWhenBuilding) {
  EXPECT_THROW(build_multipart({"x\r\n--b\r\n"}, "application/dicom", "b"), InvalidInputError);
}

// Random and mutated bodies: never a crash or a view outside the body, only parts or errors.
TEST(Multipart, RandomBytesGiveErrorsOrPartsInsideTheBody) {
  std::mt19937 rng(7);
  const std::string valid = build_multipart({"abc", "defgh"}, "application/dicom", "bnd");
  const std::string alphabet("-\r\nb\0x", 6);
  for (int trial = 0; trial < 3000; ++trial) {
    std::string body = valid;
    for (int m = 0; m < 1 + trial % 6; ++m) {
      const size_t at = rng() % body.size();
      body[at] = alphabet[rng() % alphabet.size()];
      if (rng() % 4 == 0) body.resize(at);
      if (body.empty()) body = "--";
    }
    try {
      for (const auto& p : parse_multipart(body, "bnd")) {
        EXPECT_GE(p.body.data(), body.data());
        EXPECT_LE(p.body.data() + p.body.size(), body.data() + body.size());
      }
    } catch (const InvalidInputError&) {
    }
  }
}

TEST(DicomWebEndpoint, ParsesNameAndRootAndKeepsCredentialsOutOfUrls) {
  const DicomWebEndpoint e = parse_dicomweb_endpoint("pacs=http://127.0.0.1:8042/dicom-web/");
  EXPECT_EQ(e.name, "pacs");
  EXPECT_EQ(e.origin, "http://127.0.0.1:8042");
  EXPECT_EQ(e.root, "/dicom-web");
  EXPECT_EQ(parse_dicomweb_endpoint("a=https://pacs.example").root, "");
  EXPECT_THROW(parse_dicomweb_endpoint("pacs"), InvalidInputError);
  EXPECT_THROW(parse_dicomweb_endpoint("pacs=ftp://host/x"), InvalidInputError);
  EXPECT_THROW(parse_dicomweb_endpoint("bad name=http://host"), InvalidInputError);
  try {
    parse_dicomweb_endpoint("pacs=http://user:s3cret@host/dicom-web");
    FAIL() << "credentials in the URL were accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(std::string(e.what()).find("s3cret"), std::string::npos) << e.what();
  }
  std::vector<DicomWebEndpoint> list = {e};
  apply_dicomweb_auth(list, "pacs=orthanc:pa:ss");
  EXPECT_EQ(list[0].user, "orthanc");
  EXPECT_EQ(list[0].password, "pa:ss");
  EXPECT_THROW(apply_dicomweb_auth(list, "other=u:p"), InvalidInputError);
  EXPECT_THROW(apply_dicomweb_auth(list, "pacs=nopassword"), InvalidInputError);
}

}  // namespace
}  // namespace colonflat::server
