// C-RADS colonic categories (core/study/c_rads.hpp) at every boundary of the scheme: the sizes
// 5.9/6, 9.9/10, 29.9/30 mm, the count of intermediate polyps 2 vs 3, a declared mass, an
// unmeasured finding and the coverage that makes an exam inadequate.
#include "core/study/c_rads.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/errors.hpp"

namespace colonflat {
namespace {

using C = CRadsCategory;

CRadsFinding sized(double mm) { return {mm, false}; }

TEST(CRads, FindingCategoryAtEachSizeBoundary) {
  EXPECT_EQ(c_rads_category(sized(0)), C::kC1);
  EXPECT_EQ(c_rads_category(sized(5.9)), C::kC1);
  EXPECT_EQ(c_rads_category(sized(6.0)), C::kC2);
  EXPECT_EQ(c_rads_category(sized(9.9)), C::kC2);
  EXPECT_EQ(c_rads_category(sized(10.0)), C::kC3);
  EXPECT_EQ(c_rads_category(sized(29.9)), C::kC3);
  EXPECT_EQ(c_rads_category(sized(30.0)), C::kC4);
}

TEST(CRads, ADeclaredMassIsC4WhateverItsSizeAndAnUnmeasuredFindingHasNoCategory) {
  EXPECT_EQ(c_rads_category({4.0, true}), C::kC4);
  EXPECT_EQ(c_rads_category({std::nullopt, true}), C::kC4);
  EXPECT_EQ(c_rads_category({std::nullopt, false}), std::nullopt);
}

TEST(CRads, BadSizesAreRefused) {
  EXPECT_THROW(c_rads_category(sized(-1)), InvalidInputError);
  EXPECT_THROW(c_rads_category(sized(std::nan(""))), InvalidInputError);
  EXPECT_THROW(c_rads_exam({sized(5)}, 1.5), InvalidInputError);
}

TEST(CRads, ExamWithoutFindingsIsC1) {
  const CRadsExam exam = c_rads_exam({}, 1.0);
  EXPECT_EQ(exam.category, C::kC1);
  EXPECT_FALSE(exam.inadequate);
}

TEST(CRads, DiminutivePolypsLeaveTheExamC1) {
  EXPECT_EQ(c_rads_exam({sized(5.9), sized(3), sized(5), sized(1)}, 1.0).category, C::kC1);
}

TEST(CRads, TwoIntermediatePolypsAreC2AndThreeAreC3) {
  const CRadsExam two = c_rads_exam({sized(6), sized(9.9), sized(5.9)}, 1.0);
  EXPECT_EQ(two.category, C::kC2);
  EXPECT_EQ(two.intermediate, 2);
  const CRadsExam three = c_rads_exam({sized(6), sized(9.9), sized(7)}, 1.0);
  EXPECT_EQ(three.category, C::kC3);
  EXPECT_EQ(three.intermediate, 3);
}

TEST(CRads, OneAdvancedPolypIsC3AndAMassIsC4) {
  EXPECT_EQ(c_rads_exam({sized(10), sized(4)}, 1.0).category, C::kC3);
  EXPECT_EQ(c_rads_exam({sized(29.9)}, 1.0).category, C::kC3);
  EXPECT_EQ(c_rads_exam({sized(30), sized(6)}, 1.0).category, C::kC4);
  EXPECT_EQ(c_rads_exam({{std::nullopt, true}, sized(12)}, 1.0).category, C::kC4);
}

TEST(CRads, UnmeasuredFindingsAreCountedNotCategorised) {
  const CRadsExam exam = c_rads_exam({{std::nullopt, false}, sized(7)}, 1.0);
  EXPECT_EQ(exam.category, C::kC2);
  EXPECT_EQ(exam.unmeasured, 1);
}

TEST(CRads, AnExamShowingTooLittleOfTheColonIsC0UnlessAFindingSendsToColonoscopy) {
  const double low = kAdequateCoverage - 0.01;
  const CRadsExam c1 = c_rads_exam({sized(4)}, low);
  EXPECT_TRUE(c1.inadequate);
  EXPECT_EQ(c1.category, C::kC0);
  EXPECT_EQ(c1.findings_category, C::kC1);
  EXPECT_EQ(c_rads_exam({sized(8)}, low).category, C::kC0);
  EXPECT_EQ(c_rads_exam({sized(10)}, low).category, C::kC3);
  EXPECT_EQ(c_rads_exam({sized(31)}, low).category, C::kC4);
  // At the threshold the exam is adequate.
  EXPECT_FALSE(c_rads_exam({}, kAdequateCoverage).inadequate);
}

TEST(CRads, NamesAndMeanings) {
  EXPECT_EQ(to_string(C::kC0), "C0");
  EXPECT_EQ(to_string(C::kC4), "C4");
  EXPECT_EQ(c_rads_meaning(C::kC3), "Polyp, possibly advanced adenoma");
}

}  // namespace
}  // namespace colonflat
