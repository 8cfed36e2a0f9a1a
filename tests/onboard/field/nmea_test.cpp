// NMEA 0183: framing of a byte stream into lines, checksums, each sentence type, the errors an
// operator sees, and random input that must never break the decoder or its counting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "helmtune/field/nmea.hpp"

namespace helmtune::field {
namespace {

constexpr double kTol = 1e-9;
constexpr double kMpsPerKnot = 1852.0 / 3600.0;

// Appends "*hh", the XOR of every character after the first, written as two capital hex digits.
std::string with_checksum(const std::string& sentence) {
  unsigned sum = 0;
  for (std::size_t i = 1; i < sentence.size(); ++i) sum ^= static_cast<unsigned char>(sentence[i]);
  char hex[8];
  std::snprintf(hex, sizeof hex, "*%02X", sum);
  return sentence + hex;
}

template <typename T>
T parse_as(const std::string& line, const ParseOptions& options = {}) {
  const ParseResult r = parse(line, options);
  if (!r.ok()) {
    ADD_FAILURE() << line << ": " << r.error()->text;
    return T{};
  }
  const T* s = std::get_if<T>(r.sentence());
  if (s == nullptr) {
    ADD_FAILURE() << line << ": another sentence type";
    return T{};
  }
  return *s;
}

ParseError parse_error(const std::string& line, const ParseOptions& options = {}) {
  const ParseResult r = parse(line, options);
  if (r.ok()) {
    ADD_FAILURE() << line << ": parsed, an error was expected";
    return {};
  }
  return *r.error();
}

ParseOptions declination(double deg_east) {
  ParseOptions o;
  o.declination_deg_east = deg_east;
  return o;
}

// ---- LineFramer -------------------------------------------------------------------------------

TEST(LineFramer, AcceptsLfCrlfCrAndLfcrEndings) {
  LineFramer framer;
  const std::vector<std::string> lines =
      framer.feed("$A,1\n$A,2\r\n$A,3\r$A,4\n\r$A,5\r\n\r\n\n$A,6\n");
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[0], "$A,1");
  EXPECT_EQ(lines[1], "$A,2");
  EXPECT_EQ(lines[2], "$A,3");
  EXPECT_EQ(lines[3], "$A,4");
  EXPECT_EQ(lines[4], "$A,5");
  EXPECT_EQ(lines[5], "$A,6");
  EXPECT_EQ(framer.counters().lines, 6u);
  EXPECT_EQ(framer.counters().garbage, 0u);  // empty lines between terminators are not lines
  EXPECT_EQ(framer.counters().overlong, 0u);
}

TEST(LineFramer, KeepsAPartialLineAcrossFeeds) {
  LineFramer framer;
  EXPECT_TRUE(framer.feed("$HEHDT,12").empty());
  EXPECT_TRUE(framer.feed("3.4,T").empty());
  const std::vector<std::string> lines = framer.feed("\r\n$HE");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "$HEHDT,123.4,T");
  EXPECT_EQ(framer.counters().lines, 1u);
}

TEST(LineFramer, ByteByByteGivesTheSameLines) {
  const std::string stream = "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48\r\n!AIVDM,1\r$HEHDT,1,T\n";
  LineFramer framer;
  std::vector<std::string> lines;
  for (const char c : stream) {
    for (std::string& l : framer.feed(std::string_view(&c, 1))) lines.push_back(std::move(l));
  }
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48");
  EXPECT_EQ(lines[1], "!AIVDM,1");
  EXPECT_EQ(lines[2], "$HEHDT,1,T");
}

TEST(LineFramer, DiscardsAnOverlongLineUpToItsEnd) {
  LineFramer framer(20);
  const std::string exactly_20 = "$" + std::string(19, 'x');
  const std::string too_long = "$" + std::string(20, 'y');
  const std::vector<std::string> lines =
      framer.feed(exactly_20 + "\r\n" + too_long + std::string(500, 'z') + "\r\n$OK\r\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], exactly_20);
  EXPECT_EQ(lines[1], "$OK");
  EXPECT_EQ(framer.counters().lines, 2u);
  EXPECT_EQ(framer.counters().overlong, 1u);
  EXPECT_EQ(framer.last_discard(),
            "line longer than 20 characters discarded: '$yyyyyyyyyyyyyyyyyyy'");
}

TEST(LineFramer, AMegabyteWithoutLineEndIsOneOverlongLine) {
  LineFramer framer;
  EXPECT_TRUE(framer.feed("$").empty());
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(framer.feed(std::string(1000, 'a')).empty());
  EXPECT_TRUE(framer.feed("\n").empty());
  EXPECT_EQ(framer.counters().overlong, 1u);
  EXPECT_EQ(framer.counters().garbage, 0u);
  EXPECT_EQ(framer.counters().lines, 0u);
}

TEST(LineFramer, NonPrintableBytesAndAWrongStartAreGarbage) {
  LineFramer framer;
  const std::string binary("$HEHDT,1\x00\x7f\xff,T\r\n", 15);
  EXPECT_TRUE(framer.feed(binary).empty());
  EXPECT_EQ(framer.counters().garbage, 1u);
  EXPECT_EQ(framer.last_discard(),
            "line with byte 0x00 at column 9 discarded: '$HEHDT,1\\x00\\x7F\\xFF,T'");
  EXPECT_TRUE(framer.feed("HEHDT,1,T\r\n").empty());
  EXPECT_EQ(framer.counters().garbage, 2u);
  EXPECT_EQ(framer.last_discard(), "line not starting with '$' or '!' discarded: 'HEHDT,1,T'");
  EXPECT_EQ(framer.counters().lines, 0u);
}

TEST(LineFramer, ADollarStartsANewLineAfterNoise) {
  LineFramer framer;
  // Binary noise with no line end, then a sentence; a sentence cut off by the next one.
  const std::vector<std::string> lines =
      framer.feed(std::string("\x01\x02\x03", 3) + "$HEHDT,1.0,T\r\n$HEHDT,2$HEHDT,3.0,T\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "$HEHDT,1.0,T");
  EXPECT_EQ(lines[1], "$HEHDT,3.0,T");
  EXPECT_EQ(framer.counters().garbage, 2u);
  EXPECT_EQ(framer.last_discard(), "line cut off by a new '$' at column 9 discarded: '$HEHDT,2'");
}

TEST(LineFramer, RejectsAZeroLineLength) { EXPECT_THROW(LineFramer(0), std::invalid_argument); }

// ---- Checksums --------------------------------------------------------------------------------

TEST(NmeaChecksum, MatchesPublishedSentences) {
  EXPECT_EQ(nmea_checksum("$HETHS,316.70,E*1A"), 0x1A);
  EXPECT_EQ(nmea_checksum("$HEHDM,311.40,M*18"), 0x18);
  EXPECT_EQ(nmea_checksum("$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48"), 0x48);
  EXPECT_EQ(nmea_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"),
            0x6A);
  EXPECT_EQ(nmea_checksum("$HEHDT,1.0,T"), 0x2E);  // worked by hand, XOR of "HEHDT,1.0,T"
}

TEST(NmeaChecksum, ABadChecksumNamesBoth) {
  // A manual's example whose checksum is off by one: 0x51 is right.
  const ParseError e = parse_error("$HEHDG,311.2,1.7,W,0.0,E*50");
  EXPECT_EQ(e.kind, ParseErrorKind::kBadChecksum);
  EXPECT_EQ(e.text, "checksum *50 given, *51 computed");
  EXPECT_TRUE(parse("$HEHDG,311.2,1.7,W,0.0,E*51").ok());
}

TEST(NmeaChecksum, AcceptsLowerCaseHex) {
  const auto s = parse_as<ThsSentence>("$HETHS,316.70,E*1a");
  EXPECT_NEAR(s.heading_deg_true, 316.70, kTol);
}

TEST(NmeaChecksum, AMalformedChecksumIsBad) {
  for (const char* line : {"$HETHS,316.70,E*1", "$HETHS,316.70,E*1AB", "$HETHS,316.70,E*G1",
                           "$HETHS,316.70,E*", "$HETHS,316.70,E*-1"}) {
    const ParseError e = parse_error(line);
    EXPECT_EQ(e.kind, ParseErrorKind::kBadChecksum) << line;
  }
  EXPECT_EQ(parse_error("$HETHS,316.70,E*G1").text, "checksum '*G1' is not two hex digits");
}

TEST(NmeaChecksum, AMissingChecksumIsAcceptedUnlessRequired) {
  EXPECT_NEAR(parse_as<HdtSentence>("$HEHDT,87.5,T").heading_deg_true, 87.5, kTol);
  ParseOptions required;
  required.require_checksum = true;
  const ParseError e = parse_error("$HEHDT,87.5,T", required);
  EXPECT_EQ(e.kind, ParseErrorKind::kMissingChecksum);
  EXPECT_EQ(e.text, "no checksum *hh, and one is required");
  EXPECT_NEAR(parse_as<HdtSentence>(with_checksum("$HEHDT,87.5,T"), required).heading_deg_true,
              87.5, kTol);
}

// ---- Headings ---------------------------------------------------------------------------------

TEST(NmeaHdt, TrueHeadingAndTalker) {
  const ParseResult r = parse(with_checksum("$HEHDT,274.07,T"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(type_of(*r.sentence()), SentenceType::kHdt);
  EXPECT_EQ(talker_of(*r.sentence()), "HE");
  const std::optional<HeadingFix> fix = heading_of(*r.sentence());
  ASSERT_TRUE(fix.has_value());
  EXPECT_NEAR(fix->heading_deg_true, 274.07, kTol);
  EXPECT_EQ(fix->type, SentenceType::kHdt);
  EXPECT_EQ(fix->talker, "HE");
  EXPECT_FALSE(fix->magnetic_only);
}

TEST(NmeaHdt, ThreeSixtyWrapsToZero) {
  EXPECT_EQ(parse_as<HdtSentence>(with_checksum("$GPHDT,360.0,T")).heading_deg_true, 0.0);
  EXPECT_NEAR(parse_as<HdtSentence>(with_checksum("$GPHDT,359.99,T")).heading_deg_true, 359.99,
              kTol);
}

TEST(NmeaHdt, AcceptsAnyTalker) {
  for (const char* talker : {"HE", "HC", "GP", "GN", "II", "IN", "GL", "U1"}) {
    const ParseResult r = parse(with_checksum(std::string("$") + talker + "HDT,12.5,T"));
    ASSERT_TRUE(r.ok()) << talker;
    EXPECT_EQ(talker_of(*r.sentence()), talker);
    EXPECT_NEAR(heading_of(*r.sentence())->heading_deg_true, 12.5, kTol);
  }
}

TEST(NmeaHdt, EmptyHeadingIsInvalid) {
  const ParseError e = parse_error(with_checksum("$HEHDT,,T"));
  EXPECT_EQ(e.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(e.text, "HDT: heading empty");
}

TEST(NmeaHdt, WrongFieldsAreNamed) {
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,12x.4,T")).text,
            "HDT: field 1 '12x.4' is not a number");
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,400.0,T")).text,
            "HDT: field 1 '400.0' is out of range [0, 360]");
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,-1.0,T")).text,
            "HDT: field 1 '-1.0' is out of range [0, 360]");
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,12.4,M")).text, "HDT: field 2 'M' must be T");
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,12.4")).text, "HDT: 1 field, expected 2");
  EXPECT_EQ(parse_error(with_checksum("$HEHDT,12.4,T,")).text, "HDT: 3 fields, expected 2");
  for (const char* bad : {"nan", "inf", "1e2", "0x10", "1.2.3", ".", "-", " 1"}) {
    const ParseError e = parse_error(with_checksum(std::string("$HEHDT,") + bad + ",T"));
    EXPECT_EQ(e.kind, ParseErrorKind::kUnparsable) << bad;
  }
}

TEST(NmeaHdg, DeviationAndVariationEastPositive) {
  struct Case {
    const char* body;
    double expected_deg;
  };
  for (const Case& c :
       {Case{"$HCHDG,100.0,2.0,W,5.0,E", 103.0}, Case{"$HCHDG,100.0,2.0,E,5.0,E", 107.0},
        Case{"$HCHDG,100.0,2.0,E,5.0,W", 97.0}, Case{"$HCHDG,100.0,2.0,W,5.0,W", 93.0},
        Case{"$HCHDG,358.0,1.0,E,5.0,E", 4.0}, Case{"$HCHDG,2.0,1.0,W,5.0,W", 356.0},
        Case{"$HCHDG,357.0,0.0,E,3.0,E", 0.0}, Case{"$HEHDG,311.2,1.7,W,0.0,E", 309.5}}) {
    const auto s = parse_as<HdgSentence>(with_checksum(c.body));
    EXPECT_NEAR(s.heading_deg_true, c.expected_deg, kTol) << c.body;
    EXPECT_GE(s.heading_deg_true, 0.0);
    EXPECT_LT(s.heading_deg_true, 360.0);
    EXPECT_FALSE(s.magnetic_only);
    EXPECT_FALSE(s.variation_from_config);
  }
  const auto s = parse_as<HdgSentence>(with_checksum("$HCHDG,100.0,2.0,W,5.0,E"));
  EXPECT_EQ(s.talker, "HC");
  EXPECT_NEAR(s.sensor_heading_deg, 100.0, kTol);
  EXPECT_NEAR(*s.deviation_deg_east, -2.0, kTol);
  EXPECT_NEAR(*s.variation_deg_east, 5.0, kTol);
  EXPECT_NEAR(s.variation_used_deg_east, 5.0, kTol);
}

TEST(NmeaHdg, EmptyVariationUsesTheConfiguredDeclination) {
  const std::string line = with_checksum("$HCHDG,100.0,2.0,W,,");
  const auto s = parse_as<HdgSentence>(line, declination(-3.5));
  EXPECT_NEAR(s.heading_deg_true, 94.5, kTol);
  EXPECT_TRUE(s.variation_from_config);
  EXPECT_FALSE(s.magnetic_only);
  EXPECT_FALSE(s.variation_deg_east.has_value());
  EXPECT_NEAR(s.variation_used_deg_east, -3.5, kTol);
  const std::optional<HeadingFix> fix = heading_of(Sentence{s});
  EXPECT_TRUE(fix->declination_from_config);
  EXPECT_FALSE(fix->magnetic_only);

  // The sentence's own variation wins over the configuration.
  const auto own = parse_as<HdgSentence>(with_checksum("$HCHDG,100.0,,,1.5,E"), declination(-3.5));
  EXPECT_NEAR(own.heading_deg_true, 101.5, kTol);
  EXPECT_FALSE(own.variation_from_config);
  EXPECT_FALSE(own.deviation_deg_east.has_value());
}

TEST(NmeaHdg, WithoutVariationOrDeclinationTheHeadingIsMagnetic) {
  const auto s = parse_as<HdgSentence>(with_checksum("$HCHDG,100.0,2.0,W,,"));
  EXPECT_NEAR(s.heading_deg_true, 98.0, kTol);
  EXPECT_TRUE(s.magnetic_only);
  EXPECT_FALSE(s.variation_from_config);
  const std::optional<HeadingFix> fix = heading_of(Sentence{s});
  EXPECT_TRUE(fix->magnetic_only);
  EXPECT_EQ(fix->type, SentenceType::kHdg);
  const auto bare = parse_as<HdgSentence>(with_checksum("$HCHDG,45.25,,,,"));
  EXPECT_NEAR(bare.heading_deg_true, 45.25, kTol);
  EXPECT_TRUE(bare.magnetic_only);
}

TEST(NmeaHdg, BadFieldsAreNamed) {
  EXPECT_EQ(parse_error(with_checksum("$HCHDG,abc,,,,")).text,
            "HDG: field 1 'abc' is not a number");
  EXPECT_EQ(parse_error(with_checksum("$HCHDG,100.0,2.0,,,")).text,
            "HDG: field 3 '' must be E or W");
  EXPECT_EQ(parse_error(with_checksum("$HCHDG,100.0,2.0,X,,")).text,
            "HDG: field 3 'X' must be E or W");
  EXPECT_EQ(parse_error(with_checksum("$HCHDG,100.0,,,190.0,E")).text,
            "HDG: field 4 '190.0' is out of range [0, 180]");
  EXPECT_EQ(parse_error(with_checksum("$HCHDG,100.0,,,")).text, "HDG: 4 fields, expected 5");
  const ParseError empty = parse_error(with_checksum("$HCHDG,,2.0,W,5.0,E"));
  EXPECT_EQ(empty.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(empty.text, "HDG: magnetic sensor heading empty");
}

TEST(NmeaHdm, TrueIsMagneticPlusDeclination) {
  const auto s = parse_as<HdmSentence>("$HEHDM,311.40,M*18", declination(-4.0));
  EXPECT_NEAR(s.heading_deg_magnetic, 311.4, kTol);
  EXPECT_NEAR(s.heading_deg_true, 307.4, kTol);
  EXPECT_FALSE(s.magnetic_only);
  EXPECT_NEAR(parse_as<HdmSentence>("$HEHDM,311.40,M*18", declination(50.0)).heading_deg_true, 1.4,
              kTol);
  const auto magnetic = parse_as<HdmSentence>("$HEHDM,311.40,M*18");
  EXPECT_NEAR(magnetic.heading_deg_true, 311.4, kTol);
  EXPECT_TRUE(magnetic.magnetic_only);
  EXPECT_TRUE(heading_of(Sentence{magnetic})->magnetic_only);
  EXPECT_EQ(parse_error(with_checksum("$HEHDM,,M")).kind, ParseErrorKind::kInvalid);
}

TEST(NmeaThs, HeadingAndMode) {
  const auto s = parse_as<ThsSentence>("$HETHS,316.70,E*1A");
  EXPECT_NEAR(s.heading_deg_true, 316.70, kTol);
  EXPECT_EQ(s.mode, HeadingMode::kEstimated);
  EXPECT_EQ(parse_as<ThsSentence>(with_checksum("$GPTHS,0.5,A")).mode, HeadingMode::kAutonomous);
  EXPECT_EQ(parse_as<ThsSentence>(with_checksum("$GPTHS,0.5,M")).mode, HeadingMode::kManual);
  EXPECT_EQ(parse_as<ThsSentence>(with_checksum("$GPTHS,0.5,S")).mode, HeadingMode::kSimulator);
  EXPECT_EQ(heading_of(Sentence{s})->type, SentenceType::kThs);
}

TEST(NmeaThs, ModeVIsInvalid) {
  const ParseError v = parse_error(with_checksum("$HETHS,316.70,V"));
  EXPECT_EQ(v.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(v.text, "THS: mode V, data not valid");
  EXPECT_EQ(parse_error(with_checksum("$HETHS,,V")).kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(parse_error(with_checksum("$HETHS,316.70,")).text, "THS: mode empty");
  EXPECT_EQ(parse_error(with_checksum("$HETHS,316.70,X")).text,
            "THS: field 2 'X' must be A, E, M, S or V");
}

// ---- GNSS -------------------------------------------------------------------------------------

TEST(NmeaRmc, PositionSpeedCourseTimeAndMode) {
  const auto s = parse_as<RmcSentence>(
      "$GNRMC,113616.00,A,4724.5248557,N,00937.1063064,E,0.01,11.43,100406,11.43,E,D*1C");
  EXPECT_EQ(s.talker, "GN");
  EXPECT_NEAR(*s.utc_time_of_day_s, 11 * 3600 + 36 * 60 + 16, kTol);
  EXPECT_NEAR(s.latitude_deg, 47.0 + 24.5248557 / 60.0, 1e-12);
  EXPECT_NEAR(s.longitude_deg, 9.0 + 37.1063064 / 60.0, 1e-12);
  EXPECT_NEAR(*s.speed_over_ground_mps, 0.01 * kMpsPerKnot, 1e-12);
  EXPECT_NEAR(*s.course_over_ground_deg_true, 11.43, kTol);
  EXPECT_EQ(s.mode, GnssMode::kDifferential);
  EXPECT_FALSE(heading_of(Sentence{s}).has_value());
}

TEST(NmeaRmc, BeforeNmea23WithoutModeAndSouthWest) {
  const auto s =
      parse_as<RmcSentence>("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A");
  EXPECT_NEAR(*s.utc_time_of_day_s, 12 * 3600 + 35 * 60 + 19, kTol);
  EXPECT_NEAR(s.latitude_deg, 48.0 + 7.038 / 60.0, 1e-12);
  EXPECT_NEAR(s.longitude_deg, 11.0 + 31.0 / 60.0, 1e-12);
  EXPECT_NEAR(*s.speed_over_ground_mps, 22.4 * 1852.0 / 3600.0, 1e-12);
  EXPECT_FALSE(s.mode.has_value());

  const auto sw = parse_as<RmcSentence>(
      with_checksum("$GPRMC,235960.5,A,3356.1000,S,07036.6000,W,,,010125,,,A"));
  EXPECT_NEAR(*sw.utc_time_of_day_s, 86400.5, kTol);  // a leap second
  EXPECT_NEAR(sw.latitude_deg, -(33.0 + 56.1 / 60.0), 1e-12);
  EXPECT_NEAR(sw.longitude_deg, -(70.0 + 36.6 / 60.0), 1e-12);
  EXPECT_FALSE(sw.speed_over_ground_mps.has_value());
  EXPECT_FALSE(sw.course_over_ground_deg_true.has_value());
  EXPECT_EQ(sw.mode, GnssMode::kAutonomous);

  // NMEA 4.1 adds a navigational status field.
  EXPECT_EQ(parse_as<RmcSentence>(
                with_checksum("$GNRMC,000000,A,0000.000,N,00000.000,E,1.0,,010125,,,R,S"))
                .mode,
            GnssMode::kRtk);
}

TEST(NmeaRmc, StatusVAndModeNAreInvalid) {
  const ParseError v = parse_error(with_checksum("$GPRMC,123519,V,,,,,,,230394,,"));
  EXPECT_EQ(v.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(v.text, "RMC: status V, navigation receiver warning");
  const ParseError n =
      parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E,,,230394,,,N"));
  EXPECT_EQ(n.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(n.text, "RMC: mode N, data not valid");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,,,01131.000,E,,,230394,,")).text,
            "RMC: latitude empty");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,,4807.038,N,01131.000,E,,,230394,,")).text,
            "RMC: status empty");
}

TEST(NmeaRmc, BadFieldsAreNamed) {
  const std::string tail = ",022.4,084.4,230394,003.1,W";
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4860.000,N,01131.000,E" + tail)).text,
            "RMC: field 3 '4860.000' has minutes of 60 or more");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,9100.000,N,01131.000,E" + tail)).text,
            "RMC: field 3 '9100.000' is beyond 90 degrees");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4807.038,X,01131.000,E" + tail)).text,
            "RMC: field 4 'X' must be N or S");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,-1131.000,E" + tail)).text,
            "RMC: field 5 '-1131.000' is not a longitude");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,126019,A,4807.038,N,01131.000,E" + tail)).text,
            "RMC: field 1 '126019' is not a time of day");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,12:35,A,4807.038,N,01131.000,E" + tail)).text,
            "RMC: field 1 '12:35' is not a time hhmmss");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E,fast,084.4,,,")).text,
            "RMC: field 7 'fast' is not a number");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E,1,2,3")).text,
            "RMC: 9 fields, expected 11 to 13");
  EXPECT_EQ(
      parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E" + tail + ",A,S,X")).text,
      "RMC: 14 fields, expected 11 to 13");
  EXPECT_EQ(parse_error(with_checksum("$GPRMC,123519,A,4807.038,N,01131.000,E" + tail + ",Q")).text,
            "RMC: field 12 'Q' must be A, D, E, F, M, N, P, R or S");
}

TEST(NmeaVtg, CourseAndSpeedPreferringKnots) {
  const auto s = parse_as<VtgSentence>("$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48");
  EXPECT_NEAR(*s.course_over_ground_deg_true, 54.7, kTol);
  EXPECT_NEAR(*s.course_over_ground_deg_magnetic, 34.4, kTol);
  EXPECT_NEAR(*s.speed_over_ground_mps, 5.5 * kMpsPerKnot, 1e-12);
  EXPECT_FALSE(s.speed_from_kmh);
  EXPECT_FALSE(s.mode.has_value());

  const auto kmh = parse_as<VtgSentence>(with_checksum("$GPVTG,,T,,M,,N,18.0,K,A"));
  EXPECT_NEAR(*kmh.speed_over_ground_mps, 5.0, 1e-12);
  EXPECT_TRUE(kmh.speed_from_kmh);
  EXPECT_FALSE(kmh.course_over_ground_deg_true.has_value());
  EXPECT_EQ(kmh.mode, GnssMode::kAutonomous);
}

TEST(NmeaVtg, ModeNAndNothingAreInvalid) {
  const ParseError n = parse_error(with_checksum("$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,N"));
  EXPECT_EQ(n.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(n.text, "VTG: mode N, data not valid");
  const ParseError none = parse_error(with_checksum("$GPVTG,,T,,M,,N,,K,A"));
  EXPECT_EQ(none.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(none.text, "VTG: no course and no speed");
  EXPECT_EQ(parse_error(with_checksum("$GPVTG,054.7,T,034.4,M,005.5,K,010.2,K")).text,
            "VTG: field 6 'K' must be N");
  EXPECT_EQ(parse_error(with_checksum("$GPVTG,054.7,034.4,005.5,010.2")).text,
            "VTG: 4 fields, expected 8 to 9");
}

// ---- Propeller --------------------------------------------------------------------------------

TEST(NmeaRpm, ShaftAndEngine) {
  const auto shaft = parse_as<RpmSentence>(with_checksum("$IIRPM,S,1,1200.5,-12.5,A"));
  EXPECT_EQ(shaft.talker, "II");
  EXPECT_EQ(shaft.source, RpmSource::kShaft);
  EXPECT_EQ(shaft.number, 1);
  EXPECT_NEAR(shaft.rpm, 1200.5, kTol);
  EXPECT_NEAR(*shaft.pitch_percent, -12.5, kTol);

  const auto engine = parse_as<RpmSentence>(with_checksum("$ERRPM,E,02,-850,,A"));
  EXPECT_EQ(engine.source, RpmSource::kEngine);
  EXPECT_EQ(engine.number, 2);
  EXPECT_NEAR(engine.rpm, -850.0, kTol);
  EXPECT_FALSE(engine.pitch_percent.has_value());
  EXPECT_EQ(type_of(Sentence{engine}), SentenceType::kRpm);
}

TEST(NmeaRpm, StatusVIsInvalidAndBadFieldsAreNamed) {
  const ParseError v = parse_error(with_checksum("$IIRPM,S,1,1200.5,,V"));
  EXPECT_EQ(v.kind, ParseErrorKind::kInvalid);
  EXPECT_EQ(v.text, "RPM: status V, data not valid");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,S,1,,,A")).text, "RPM: speed empty");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,X,1,1200,,A")).text,
            "RPM: field 1 'X' must be S or E");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,,1,1200,,A")).text, "RPM: field 1 '' must be S or E");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,S,1a,1200,,A")).text,
            "RPM: field 2 '1a' is not a shaft or engine number 0 to 99");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,S,1,1200,101,A")).text,
            "RPM: field 4 '101' is out of range [-100, 100]");
  EXPECT_EQ(parse_error(with_checksum("$IIRPM,S,1,1200,,B")).text,
            "RPM: field 5 'B' must be A or V");
}

// ---- Other lines ------------------------------------------------------------------------------

TEST(NmeaParse, OtherSentencesAreUnsupported) {
  struct Case {
    std::string line;
    std::string text;
  };
  for (const Case& c :
       {Case{with_checksum("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
             "sentence 'GPGGA' is not handled"},
        Case{with_checksum("$PGRME,15.0,M,45.0,M,25.0,M"),
             "proprietary sentence 'PGRME' is not handled"},
        Case{with_checksum("$PSXN,23,0.02,-0.76,330.56"),
             "proprietary sentence 'PSXN' is not handled"},
        Case{with_checksum("!AIVDM,1,1,,B,177KQJ5000G?tO`K>RA1wUbN0TKH,0"),
             "encapsulated sentence '!AIVDM' is not handled"},
        Case{with_checksum("$HEROT,-0.3,A"), "sentence 'HEROT' is not handled"}}) {
    const ParseError e = parse_error(c.line);
    EXPECT_EQ(e.kind, ParseErrorKind::kUnsupported) << c.line;
    EXPECT_EQ(e.text, c.text);
  }
}

TEST(NmeaParse, MalformedLinesAreUnparsable) {
  EXPECT_EQ(parse_error("").text, "empty line");
  EXPECT_EQ(parse_error("HEHDT,1,T").text, "line does not start with '$' or '!'");
  EXPECT_EQ(parse_error("$GPHD,1").text, "address 'GPHD' is not a talker id and a sentence type");
  EXPECT_EQ(parse_error("$gphdt,1,T").text,
            "address 'gphdt' is not a talker id and a sentence type");
  EXPECT_EQ(parse_error("$").kind, ParseErrorKind::kUnparsable);
  EXPECT_EQ(parse_error("$*00").kind, ParseErrorKind::kUnparsable);
  EXPECT_EQ(parse_error(std::string("$HEHDT,1\x01,T", 11)).text,
            "byte 0x01 at column 9 is not printable ASCII");
}

TEST(NmeaParse, OptionsAreChecked) {
  EXPECT_THROW(check(declination(200.0)), std::invalid_argument);
  EXPECT_THROW(check(declination(std::nan(""))), std::invalid_argument);
  EXPECT_NO_THROW(check(declination(-180.0)));
  EXPECT_THROW(NmeaDecoder(declination(-181.0)), std::invalid_argument);
  EXPECT_THROW(NmeaDecoder({}, 0), std::invalid_argument);
  try {
    check(declination(200.0));
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "declination_deg_east must be in [-180, 180], got 200");
  }
}

TEST(NmeaParse, NamesOfKinds) {
  EXPECT_STREQ(to_string(ParseErrorKind::kBadChecksum), "bad_checksum");
  EXPECT_STREQ(to_string(ParseErrorKind::kMissingChecksum), "missing_checksum");
  EXPECT_STREQ(to_string(ParseErrorKind::kUnparsable), "unparsable");
  EXPECT_STREQ(to_string(ParseErrorKind::kUnsupported), "unsupported");
  EXPECT_STREQ(to_string(ParseErrorKind::kInvalid), "invalid");
  EXPECT_STREQ(to_string(SentenceType::kThs), "THS");
  EXPECT_STREQ(to_string(HeadingMode::kEstimated), "estimated");
  EXPECT_STREQ(to_string(GnssMode::kFloatRtk), "float RTK");
}

// ---- NmeaDecoder ------------------------------------------------------------------------------

TEST(NmeaDecoder, ABurstOfSentencesInOneFeed) {
  std::string burst;
  for (int i = 0; i < 500; ++i) {
    burst += with_checksum("$HEHDT," + std::to_string(i % 360) + ".5,T") + "\r\n";
  }
  NmeaDecoder decoder;
  const std::vector<Sentence> sentences = decoder.feed(burst);
  ASSERT_EQ(sentences.size(), 500u);
  for (int i = 0; i < 500; ++i) {
    EXPECT_NEAR(std::get<HdtSentence>(sentences[i]).heading_deg_true, i % 360 + 0.5, kTol);
  }
  EXPECT_EQ(decoder.counters().ok, 500u);
  EXPECT_EQ(decoder.counters().total(), 500u);
  EXPECT_EQ(decoder.counters().last_error, "");
}

TEST(NmeaDecoder, ASentenceSplitByteByByte) {
  const std::string stream =
      "$GNRMC,113616.00,A,4724.5248557,N,00937.1063064,E,0.01,11.43,100406,"
      "11.43,E,D*1C\r\n$HETHS,316.70,E*1A\r";
  NmeaDecoder decoder;
  std::vector<Sentence> sentences;
  for (const char c : stream) {
    for (Sentence& s : decoder.feed(std::string_view(&c, 1))) sentences.push_back(std::move(s));
  }
  ASSERT_EQ(sentences.size(), 2u);
  EXPECT_NEAR(std::get<RmcSentence>(sentences[0]).latitude_deg, 47.0 + 24.5248557 / 60.0, 1e-12);
  EXPECT_NEAR(std::get<ThsSentence>(sentences[1]).heading_deg_true, 316.70, kTol);
  EXPECT_EQ(decoder.counters().ok, 2u);
}

TEST(NmeaDecoder, CrOnlyAndLfOnlyStreams) {
  for (const char* end : {"\r", "\n"}) {
    NmeaDecoder decoder;
    const std::vector<Sentence> sentences =
        decoder.feed("$HEHDM,311.40,M*18" + std::string(end) + "$HETHS,316.70,E*1A" + end +
                     "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48" + end);
    ASSERT_EQ(sentences.size(), 3u);
    EXPECT_EQ(type_of(sentences[0]), SentenceType::kHdm);
    EXPECT_EQ(type_of(sentences[1]), SentenceType::kThs);
    EXPECT_EQ(type_of(sentences[2]), SentenceType::kVtg);
  }
}

TEST(NmeaDecoder, CountsEveryKindOnceAndQuotesTheLastError) {
  ParseOptions options;
  options.require_checksum = true;
  NmeaDecoder decoder(options, 82);
  const std::string stream =
      "$HETHS,316.70,E*1A\r\n"                     // ok
      "$HEHDG,311.2,1.7,W,0.0,E*50\r\n"            // bad checksum
      "$HEHDT,87.5,T\r\n"                          // missing checksum
      + with_checksum("$HCHDG,abc,,,,") + "\r\n"   // unparsable
      + with_checksum("$GPGGA,1,2") + "\r\n"       // unsupported
      + with_checksum("$HETHS,316.70,V") + "\r\n"  // invalid
      + "$" + std::string(100, 'A') + "\r\n"       // overlong
      + std::string("\x07\x08zz\r\n");             // garbage
  const std::vector<Sentence> sentences = decoder.feed(stream);
  EXPECT_EQ(sentences.size(), 1u);
  const NmeaCounters& c = decoder.counters();
  EXPECT_EQ(c.ok, 1u);
  EXPECT_EQ(c.bad_checksum, 1u);
  EXPECT_EQ(c.missing_checksum, 1u);
  EXPECT_EQ(c.unparsable, 1u);
  EXPECT_EQ(c.unsupported, 1u);
  EXPECT_EQ(c.invalid, 1u);
  EXPECT_EQ(c.overlong, 1u);
  EXPECT_EQ(c.garbage, 1u);
  EXPECT_EQ(c.total(), 8u);
  EXPECT_EQ(c.last_error, "line with byte 0x07 at column 1 discarded: '\\x07\\x08zz'");

  decoder.feed(with_checksum("$HCHDG,abc,,,,") + "\r\n");
  EXPECT_EQ(decoder.counters().last_error,
            "HDG: field 1 'abc' is not a number in '" + with_checksum("$HCHDG,abc,,,,") + "'");
  // Unsupported sentences are for other listeners: not an error.
  decoder.feed(with_checksum("$GPGSV,1,1,00") + "\r\n");
  EXPECT_EQ(decoder.counters().unsupported, 2u);
  EXPECT_EQ(decoder.counters().last_error.substr(0, 27), "HDG: field 1 'abc' is not a");
}

TEST(NmeaDecoder, LastErrorKeepsTheOrderOfTheStream) {
  NmeaDecoder decoder;
  // A discarded line before a bad sentence: the sentence is the last problem.
  decoder.feed("zz\r\n" + with_checksum("$HETHS,1.0,V") + "\r\n");
  EXPECT_EQ(decoder.counters().last_error,
            "THS: mode V, data not valid in '" + with_checksum("$HETHS,1.0,V") + "'");
  // A bad sentence before a discarded line: the discarded line is.
  decoder.feed(with_checksum("$HETHS,1.0,V") + "\r\nzz\r\n");
  EXPECT_EQ(decoder.counters().last_error, "line not starting with '$' or '!' discarded: 'zz'");
}

TEST(NmeaDecoder, QuotesAreCutAtSixtyCharacters) {
  NmeaDecoder decoder;
  const std::string line = with_checksum(
      "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,"
      "003.1,W,A,S,X");
  decoder.feed(line + "\r\n");
  EXPECT_EQ(decoder.counters().last_error,
            "RMC: 14 fields, expected 11 to 13 in '" + line.substr(0, 60) + "...'");
}

TEST(NmeaDecoder, BinaryNoiseBetweenSentencesLosesNoSentence) {
  std::mt19937 rng(20261220);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> length(1, 300);
  std::string stream;
  int noise_bursts = 0;
  for (int i = 0; i < 200; ++i) {
    // Noise that holds no '$' or '!' and may or may not end in a line end.
    std::string noise;
    const int n = length(rng);
    for (int k = 0; k < n; ++k) {
      char c = static_cast<char>(byte(rng));
      if (c == '$' || c == '!') c = '\x01';
      noise.push_back(c);
    }
    if (i % 2 == 0) {
      stream += noise;
      ++noise_bursts;
    }
    stream += with_checksum("$HEHDT," + std::to_string(i) + ".25,T") + "\r\n";
  }
  NmeaDecoder decoder;
  const std::vector<Sentence> sentences = decoder.feed(stream);
  ASSERT_EQ(sentences.size(), 200u);
  for (int i = 0; i < 200; ++i) {
    EXPECT_NEAR(heading_of(sentences[i])->heading_deg_true, i + 0.25, kTol);
  }
  EXPECT_EQ(decoder.counters().ok, 200u);
  EXPECT_GE(decoder.counters().garbage + decoder.counters().overlong,
            static_cast<std::uint64_t>(noise_bursts));
  EXPECT_EQ(decoder.counters().bad_checksum + decoder.counters().unparsable, 0u);
}

// The lines the framer must see: maximal runs between CR/LF, also cut before each '$' or '!'.
std::uint64_t count_lines(const std::string& bytes) {
  std::uint64_t lines = 0;
  std::size_t run = 0;
  for (const char c : bytes) {
    if (c == '\r' || c == '\n' || c == '$' || c == '!') {
      if (run > 0) ++lines;
      run = c == '$' || c == '!' ? 1 : 0;
    } else {
      ++run;
    }
  }
  return lines;
}

NmeaCounters feed_in_chunks(NmeaDecoder& decoder, const std::string& bytes, std::mt19937& rng,
                            std::vector<Sentence>& sentences) {
  std::uniform_int_distribution<std::size_t> chunk(1, 97);
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min(chunk(rng), bytes.size() - at);
    for (Sentence& s : decoder.feed(std::string_view(bytes).substr(at, n))) {
      sentences.push_back(std::move(s));
    }
    at += n;
  }
  return decoder.counters();
}

void expect_same_counters(const NmeaCounters& a, const NmeaCounters& b) {
  EXPECT_EQ(a.ok, b.ok);
  EXPECT_EQ(a.bad_checksum, b.bad_checksum);
  EXPECT_EQ(a.missing_checksum, b.missing_checksum);
  EXPECT_EQ(a.unparsable, b.unparsable);
  EXPECT_EQ(a.unsupported, b.unsupported);
  EXPECT_EQ(a.invalid, b.invalid);
  EXPECT_EQ(a.overlong, b.overlong);
  EXPECT_EQ(a.garbage, b.garbage);
  EXPECT_EQ(a.last_error, b.last_error);
}

TEST(NmeaDecoderFuzz, RandomBytesInRandomChunksAreEachCountedOnce) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string bytes;
  for (int i = 0; i < 200 * 1024; ++i) bytes.push_back(static_cast<char>(byte(rng)));
  bytes += "\n";  // ends the last line

  NmeaDecoder chunked;
  std::vector<Sentence> chunked_sentences;
  NmeaCounters c;
  EXPECT_NO_THROW(c = feed_in_chunks(chunked, bytes, rng, chunked_sentences));
  EXPECT_EQ(c.total(), count_lines(bytes));
  EXPECT_GT(c.total(), 1000u);
  EXPECT_EQ(chunked_sentences.size(), c.ok);

  NmeaDecoder whole;
  std::vector<Sentence> whole_sentences;
  EXPECT_NO_THROW(whole_sentences = whole.feed(bytes));
  expect_same_counters(whole.counters(), c);
  EXPECT_EQ(whole_sentences.size(), chunked_sentences.size());
}

TEST(NmeaDecoderFuzz, NmeaLikeNoiseWithSentencesInIt) {
  // Bytes drawn mostly from the characters of NMEA, so that the parser sees near-sentences:
  // addresses, commas, numbers, '*' and hex digits, line ends.
  constexpr char kChars[] = "$$!,,,,***0123456789.-ABCDEFGHMNPRSTVWaf\r\n\x00\xff";
  const std::string alphabet(kChars, sizeof kChars - 1);
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1);
  std::uniform_int_distribution<int> sentence_every(20, 200);
  const std::vector<std::string> valid = {
      "$HETHS,316.70,E*1A",
      "$HEHDM,311.40,M*18",
      "$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48",
      "$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A",
      with_checksum("$IIRPM,S,1,1200.5,-12.5,A"),
      with_checksum("$HCHDG,100.0,2.0,W,5.0,E")};
  std::string bytes;
  std::uint64_t inserted = 0;
  while (bytes.size() < 200 * 1024) {
    const int n = sentence_every(rng);
    for (int k = 0; k < n; ++k) bytes.push_back(alphabet[pick(rng)]);
    bytes += "\r\n" + valid[inserted % valid.size()] + "\r\n";
    ++inserted;
  }
  NmeaDecoder decoder(declination(2.0));
  std::vector<Sentence> sentences;
  NmeaCounters c;
  EXPECT_NO_THROW(c = feed_in_chunks(decoder, bytes, rng, sentences));
  EXPECT_EQ(c.total(), count_lines(bytes));
  EXPECT_GE(c.ok, inserted);
  EXPECT_EQ(sentences.size(), c.ok);
  EXPECT_GT(c.bad_checksum + c.unparsable + c.garbage, 100u);
  for (const Sentence& s : sentences) {
    if (const std::optional<HeadingFix> fix = heading_of(s)) {
      EXPECT_GE(fix->heading_deg_true, 0.0);
      EXPECT_LT(fix->heading_deg_true, 360.0);
    }
  }
}

}  // namespace
}  // namespace helmtune::field
