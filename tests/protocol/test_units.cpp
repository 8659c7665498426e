#include <gtest/gtest.h>

#include <string>

#include "protocol/display.hpp"
#include "units/units.hpp"

namespace {

using pressrig::units::Dimension;
using pressrig::units::parse_as;
using pressrig::units::parse_quantity;
using pressrig::units::UnitError;
namespace dims = pressrig::units::dims;

struct GoodCase {
  const char* text;
  double expected_si;
  Dimension dimension;
};

class ParsesQuantity : public testing::TestWithParam<GoodCase> {};

TEST_P(ParsesQuantity, ToSiValueAndDimension) {
  const auto& c = GetParam();
  const auto q = parse_quantity(c.text);
  EXPECT_NEAR(q.value, c.expected_si, 1e-12 * std::abs(c.expected_si)) << c.text;
  EXPECT_EQ(q.dimension, c.dimension) << c.text;
}

INSTANTIATE_TEST_SUITE_P(
    Brief, ParsesQuantity,
    testing::Values(
        GoodCase{"0.1 mm/min", 0.1e-3 / 60, dims::velocity}, GoodCase{"0.5 MPa", 0.5e6, dims::stress},
        GoodCase{"9.8e-3 1/s", 9.8e-3, dims::frequency}, GoodCase{"1 Hz", 1.0, dims::frequency},
        GoodCase{"1.8e-3", 1.8e-3, dims::dimensionless}, GoodCase{"300 kN", 3e5, dims::force},
        GoodCase{"5.08 cm", 0.0508, dims::length}, GoodCase{"355 um", 355e-6, dims::length},
        GoodCase{"355 \xC2\xB5m", 355e-6, dims::length}, GoodCase{"355 \xCE\xBCm", 355e-6, dims::length},
        GoodCase{"20.27 cm2", 20.27e-4, dims::area}, GoodCase{"20.27 cm^2", 20.27e-4, dims::area},
        GoodCase{"2500 kg/m3", 2500.0, dims::density}, GoodCase{"1 h", 3600.0, dims::time},
        GoodCase{"3600 s", 3600.0, dims::time}, GoodCase{"10 ms", 0.01, dims::time},
        GoodCase{"100 Hz", 100.0, dims::frequency}, GoodCase{"2 min", 120.0, dims::time},
        GoodCase{"0.232 kg", 0.232, dims::mass}, GoodCase{"5 g", 5e-3, dims::mass},
        GoodCase{"20 N/s", 20.0, dims::force_rate}, GoodCase{"0.5 MPa/s", 0.5e6, dims::stress_rate},
        GoodCase{"2 N*m", 2.0, Dimension{2, 1, -2}}, GoodCase{"2 N.m", 2.0, Dimension{2, 1, -2}},
        GoodCase{"3 m/s^2", 3.0, Dimension{1, 0, -2}}, GoodCase{"4 m^-1", 4.0, Dimension{-1, 0, 0}},
        GoodCase{"7 mHz", 7e-3, dims::frequency}, GoodCase{"1 GPa", 1e9, dims::stress},
        GoodCase{"29 GPa", 29e9, dims::stress}, GoodCase{"3 nm", 3e-9, dims::length},
        GoodCase{"-2 mm", -2e-3, dims::length}, GoodCase{"+2 mm", 2e-3, dims::length},
        GoodCase{"  4 MPa  ", 4e6, dims::stress}, GoodCase{"5mm", 5e-3, dims::length},
        GoodCase{".5 s", 0.5, dims::time}, GoodCase{"1e3 N", 1e3, dims::force},
        GoodCase{"2 Mg", 2e3, dims::mass}, GoodCase{"6.6e-5 1/s", 6.6e-5, dims::frequency},
        GoodCase{"1 kN/min", 1e3 / 60, dims::force_rate},
        // the radian: docs/dem.md's angular velocities in rad/s had been "unknown unit rad"; an angle of its
        // own, so that rad/s is no frequency (2 pi rad/s is 1 Hz)
        GoodCase{"10 rad/s", 10.0, dims::angular_velocity}, GoodCase{"0.5 rad", 0.5, dims::angle},
        GoodCase{"3 rad*Hz", 3.0, dims::angular_velocity}));

struct BadCase {
  const char* text;
  const char* fragment;
};

class RejectsQuantity : public testing::TestWithParam<BadCase> {};

TEST_P(RejectsQuantity, WithMessageNamingTheProblem) {
  const auto& c = GetParam();
  try {
    parse_quantity(c.text);
    FAIL() << "accepted \"" << c.text << "\"";
  } catch (const UnitError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(c.fragment), std::string::npos) << message;
    EXPECT_NE(message.find(std::string("\"") + c.text + "\""), std::string::npos)
        << "names the text: " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Junk, RejectsQuantity,
    testing::Values(BadCase{"", "empty"}, BadCase{"   ", "empty"}, BadCase{"mm", "expected a number"},
                    BadCase{"nan", "expected a number"}, BadCase{"inf MPa", "expected a number"},
                    BadCase{"1e999 Pa", "the number is beyond the range of a double"},
                    BadCase{"1e-999 Pa", "the number is too small for a double"},
                    BadCase{"1e999 e-m",
                            "the number is beyond the range of a double"},  // not the unit's "e-"
                    BadCase{"5 furlongs", "unknown unit \"furlongs\""}, BadCase{"5 mm mm", "unexpected ' '"},
                    BadCase{"5 mm)", "unexpected ')'"}, BadCase{"5 m/s/s", "more than one '/'"},
                    BadCase{"5 m^", "missing exponent"}, BadCase{"5 m^0", "exponent must be 1 to 9"},
                    BadCase{"5 kmin", "unknown unit \"kmin\""}, BadCase{"5 kh", "unknown unit \"kh\""},
                    BadCase{"5 %", "expected a unit symbol"}, BadCase{"5 m*", "expected a unit symbol"},
                    BadCase{"5 /s", "expected a unit symbol"}, BadCase{"5,0 m", "unexpected ','"},
                    BadCase{"1/s", "unexpected '/'"}, BadCase{"0x10 m", "unknown unit \"x\""},
                    BadCase{"5 Kg", "unknown unit \"Kg\""}, BadCase{"5 mrad", "unknown unit \"mrad\""},
                    BadCase{"5 krad/s", "unknown unit \"krad\""},
                    // finite as written, infinite in SI: a limit or a duration would read as none
                    BadCase{"1e308 km", "beyond the range of a double"},
                    BadCase{"1e306 h", "beyond the range of a double"}));

// A message quotes at most 60 characters of what it refuses, once: a 100 kB unit came back whole, twice.
TEST(ParseQuantity, AHugeValueIsQuotedCutShort) {
  const std::string huge = "0.5 mm" + std::string(100000, 'm') + "/s";
  try {
    parse_quantity(huge);
    FAIL();
  } catch (const UnitError& error) {
    const std::string what = error.what();
    EXPECT_LT(what.size(), 300u) << what.substr(0, 300);
    EXPECT_NE(what.find("unknown unit \"mmmm"), std::string::npos) << what.substr(0, 300);
    EXPECT_NE(what.find("...\""), std::string::npos) << what.substr(0, 300);
  }
  // cut at a character's boundary: a value of two-byte characters stays UTF-8 (a cut through one had made
  // `validate --json` fail on its own message)
  const std::string accents = "1 a";
  std::string value = accents;
  for (int k = 0; k < 40; ++k) value += "\xC3\xA9";  // e acute
  try {
    parse_quantity(value);
    FAIL();
  } catch (const UnitError& error) {
    const std::string what = error.what();
    const std::size_t cut = what.find("...");
    ASSERT_NE(cut, std::string::npos) << what;
    EXPECT_EQ(what.compare(cut - 2, 2, "\xC3\xA9"), 0) << "cut inside a character: " << what;
    EXPECT_EQ(std::string(error.reason()).find(value.substr(0, 10)), std::string::npos)
        << "the reason repeats the value";
  }
}

// The character after an exponent was shown as its first byte alone ("unexpected '\xE2'"), which is no
// UTF-8: `validate --json` failed on the message. It is shown whole, named by its code point when a reader
// could not see it (a no-break space) or it is no character at all.
TEST(ParseQuantity, AnUnexpectedCharacterIsShownWhole) {
  const auto reason = [](const std::string& text) {
    try {
      parse_quantity(text);
    } catch (const UnitError& error) {
      return error.reason();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(reason("1 s2\xE2\x82\xAC"), "unexpected '\xE2\x82\xAC' (U+20AC) in the unit \"s2\xE2\x82\xAC\"");
  EXPECT_NE(reason("2500 kg/m3\xC2\xA0").find("unexpected '\xC2\xA0' (U+00A0)"), std::string::npos);
  EXPECT_NE(reason("1 s\x1B]0;x").find("unexpected U+001B in"), std::string::npos);
  EXPECT_NE(reason("1 s2\xC2\x9B").find("unexpected U+009B in"), std::string::npos);
  EXPECT_NE(reason("1 s2\xFF").find("unexpected byte 0xFF in"), std::string::npos);
  EXPECT_NE(reason("1 s2\xE2\x82").find("unexpected byte 0xE2 in"), std::string::npos);  // cut short
  EXPECT_NE(reason("5\x01").find("unexpected U+0001 after the number"), std::string::npos);
}

TEST(ParseAs, ReturnsSiValueForTheExpectedDimension) {
  EXPECT_DOUBLE_EQ(parse_as("0.5 MPa", dims::stress), 5e5);
  EXPECT_DOUBLE_EQ(parse_as("1.76e-3", dims::dimensionless), 1.76e-3);
}

TEST(ParseAs, NamesBothDimensionsWhenTheyDiffer) {
  try {
    parse_as("5 mm", dims::stress);
    FAIL();
  } catch (const UnitError& error) {
    EXPECT_STREQ(error.what(), "expected a stress (Pa), got a length (m) in \"5 mm\"");
  }
}

TEST(ParseAs, DistinguishesDimensionlessFromFrequency) {
  EXPECT_THROW(parse_as("9.8e-3", dims::frequency), UnitError);
  EXPECT_THROW(parse_as("9.8e-3 1/s", dims::dimensionless), UnitError);
}

// A cycle frequency given as an angular one would run 2 pi times too fast: "12.566 rad/s" (2 Hz) was read
// as 12.57 Hz once the radian was a unit.
TEST(ParseAs, AnAngularVelocityIsNoFrequency) {
  try {
    parse_as("12.566 rad/s", dims::frequency);
    FAIL();
  } catch (const UnitError& error) {
    EXPECT_STREQ(error.what(),
                 "expected a frequency or rate (1/s), got an angular velocity (rad/s) in \"12.566 rad/s\"");
  }
  EXPECT_DOUBLE_EQ(parse_as("10 rad/s", dims::angular_velocity), 10.0);
}

TEST(SiUnit, WritesNamedAndComposedUnits) {
  EXPECT_EQ(pressrig::units::si_unit(dims::stress), "Pa");
  EXPECT_EQ(pressrig::units::si_unit(dims::frequency), "1/s");
  EXPECT_EQ(pressrig::units::si_unit(Dimension{1, 0, -2}), "m*s^-2");
  EXPECT_EQ(pressrig::units::describe(dims::length), "a length (m)");
}

// Durations as `validate` shows them: hundredths below 10 s, h:mm:ss from there, with no 0:00:010.00 between.
TEST(ShowDuration, ShortStagesInHundredthsAndLongerOnesInWholeSeconds) {
  using pressrig::protocol::show_duration;
  EXPECT_EQ(show_duration(0.18), "0:00:00.18");
  EXPECT_EQ(show_duration(9.99), "0:00:09.99");
  EXPECT_EQ(show_duration(9.996), "0:00:10");
  EXPECT_EQ(show_duration(9.999), "0:00:10");
  EXPECT_EQ(show_duration(59.999), "0:01:00");
  EXPECT_EQ(show_duration(3600 * 17.7), "17:42:00");
}

}  // namespace
