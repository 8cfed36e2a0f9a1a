// NMEA output: exact sentences for known values, the checksum against one computed by hand,
// every sentence read back by parse() to the values it was made from (rounding, wrap at 360,
// hemispheres, minute carry), invalid data read back as invalid, and bad arguments named.
#include "helmtune/field/nmea_format.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "helmtune/field/nmea.hpp"

namespace helmtune::field {
namespace {

// Checksums required, as the agent reads its sensors.
ParseOptions strict() {
  ParseOptions o;
  o.require_checksum = true;
  return o;
}

constexpr double kMpsPerKnot = 1852.0 / 3600.0;

// The sentence without its CRLF, parsed with the checksum required.
Sentence parse_ok(const std::string& sentence) {
  EXPECT_GE(sentence.size(), 2u);
  EXPECT_EQ(sentence.substr(sentence.size() - 2), "\r\n");
  const ParseResult r = parse(sentence.substr(0, sentence.size() - 2), strict());
  if (!r.ok()) ADD_FAILURE() << sentence << ": " << r.error()->text;
  return r.ok() ? *r.sentence() : Sentence{};
}

ParseErrorKind parse_error(const std::string& sentence) {
  const ParseResult r = parse(sentence.substr(0, sentence.size() - 2), strict());
  EXPECT_FALSE(r.ok()) << sentence;
  return r.ok() ? ParseErrorKind::kUnparsable : r.error()->kind;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(NmeaSentence, ChecksumIsTheXorOfTheBody) {
  // 'A' ^ 'B' = 0x41 ^ 0x42 = 0x03.
  EXPECT_EQ(nmea_sentence("AB"), "$AB*03\r\n");
  unsigned sum = 0;
  for (const char c : std::string("HEHDT,123.4,T")) sum ^= static_cast<unsigned char>(c);
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02X", sum);
  EXPECT_EQ(nmea_sentence("HEHDT,123.4,T"), std::string("$HEHDT,123.4,T*") + hex + "\r\n");
}

TEST(NmeaSentence, RejectsReservedAndNonPrintableBytes) {
  EXPECT_NE(error_of([] { nmea_sentence(""); }).find("empty"), std::string::npos);
  EXPECT_NE(error_of([] { nmea_sentence("HEHDT*1"); }).find("column 6"), std::string::npos);
  EXPECT_NE(error_of([] { nmea_sentence("HE$HDT"); }).find("byte 36"), std::string::npos);
  EXPECT_NE(error_of([] { nmea_sentence("HEHDT\r"); }).find("byte 13"), std::string::npos);
}

TEST(FormatHdt, KnownSentenceAndOneDecimal) {
  EXPECT_EQ(format_hdt("HE", 123.44), nmea_sentence("HEHDT,123.4,T"));
  EXPECT_EQ(format_hdt("HE", 5.0), nmea_sentence("HEHDT,5.0,T"));
  EXPECT_EQ(format_hdt("HE", 359.96), nmea_sentence("HEHDT,0.0,T"));  // rounds onto 360
  EXPECT_EQ(format_hdt("HE", -10.0), nmea_sentence("HEHDT,350.0,T"));
  EXPECT_EQ(format_hdt("HE", 725.0), nmea_sentence("HEHDT,5.0,T"));
}

TEST(FormatHdt, ParsesBackToTheHeading) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> heading(-720.0, 720.0);
  for (int i = 0; i < 2000; ++i) {
    const double h = heading(rng);
    const auto s = std::get<HdtSentence>(parse_ok(format_hdt("HE", h)));
    EXPECT_EQ(s.talker, "HE");
    double expected = std::fmod(h, 360.0);
    if (expected < 0.0) expected += 360.0;
    // Within half a decimal, modulo the wrap.
    const double diff = std::remainder(s.heading_deg_true - expected, 360.0);
    EXPECT_LE(std::abs(diff), 0.05 + 1e-9) << h;
    EXPECT_GE(s.heading_deg_true, 0.0);
    EXPECT_LT(s.heading_deg_true, 360.0);
  }
}

TEST(FormatHdt, RejectsBadTalkerAndHeading) {
  EXPECT_NE(error_of([] { format_hdt("H", 1.0); }).find("talker"), std::string::npos);
  EXPECT_NE(error_of([] { format_hdt("he", 1.0); }).find("'he'"), std::string::npos);
  EXPECT_NE(error_of([] { format_hdt("HE", std::nan("")); }).find("heading_deg must be finite"),
            std::string::npos);
}

TEST(FormatRmc, KnownSentence) {
  // 12:34:56.78 UTC, 45 deg 30.5' N, 14 deg 15.25' W, 3 kn, course 271.5 deg.
  EXPECT_EQ(format_rmc("GP", 45296.78, 45.0 + 30.5 / 60.0, -(14.0 + 15.25 / 60.0),
                       3.0 * kMpsPerKnot, 271.5, true, "010625"),
            nmea_sentence("GPRMC,123456.78,A,4530.50000,N,01415.25000,W,3.00,271.5,010625,,,A"));
}

TEST(FormatRmc, ParsesBackToTheValues) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lat(-90.0, 90.0), lon(-180.0, 180.0), sog(0.0, 20.0),
      cog(0.0, 360.0), utc(0.0, 86399.99);
  for (int i = 0; i < 2000; ++i) {
    const double t = utc(rng), la = lat(rng), lo = lon(rng), v = sog(rng), c = cog(rng);
    const auto s = std::get<RmcSentence>(parse_ok(format_rmc("GP", t, la, lo, v, c, true)));
    EXPECT_EQ(s.talker, "GP");
    ASSERT_TRUE(s.utc_time_of_day_s.has_value());
    EXPECT_NEAR(*s.utc_time_of_day_s, t, 0.005 + 1e-9);
    EXPECT_NEAR(s.latitude_deg, la, 0.5e-5 / 60.0 + 1e-12);
    EXPECT_NEAR(s.longitude_deg, lo, 0.5e-5 / 60.0 + 1e-12);
    ASSERT_TRUE(s.speed_over_ground_mps.has_value());
    EXPECT_NEAR(*s.speed_over_ground_mps, v, 0.005 * kMpsPerKnot + 1e-12);
    ASSERT_TRUE(s.course_over_ground_deg_true.has_value());
    EXPECT_LE(std::abs(std::remainder(*s.course_over_ground_deg_true - c, 360.0)), 0.05 + 1e-9);
    ASSERT_TRUE(s.mode.has_value());
    EXPECT_EQ(*s.mode, GnssMode::kAutonomous);
  }
}

TEST(FormatRmc, MinutesCarryIntoTheDegreeAndTimeIntoTheNextDay) {
  const auto s = std::get<RmcSentence>(
      parse_ok(format_rmc("GP", 86399.999, 44.9999999999, -13.9999999999, 0.0, 0.0, true)));
  EXPECT_EQ(s.latitude_deg, 45.0);
  EXPECT_EQ(s.longitude_deg, -14.0);
  EXPECT_EQ(*s.utc_time_of_day_s, 0.0);
  EXPECT_NE(format_rmc("GP", 0.0, 44.9999999999, -13.9999999999, 0.0, 0.0, true)
                .find(",4500.00000,N,01400.00000,W,"),
            std::string::npos);
  // Tiny negative values round to zero: no "S" or "W" on 0.
  EXPECT_NE(
      format_rmc("GP", 0.0, -1e-12, -1e-12, 0.0, 0.0, true).find(",0000.00000,N,00000.00000,E,"),
      std::string::npos);
}

TEST(FormatRmc, InvalidFixReadsBackAsInvalid) {
  EXPECT_EQ(parse_error(format_rmc("GP", 10.0, 45.0, 14.0, 1.0, 90.0, false)),
            ParseErrorKind::kInvalid);
}

TEST(FormatRmc, RejectsBadValuesNamingThem) {
  EXPECT_EQ(error_of([] { format_rmc("GP", 0.0, 91.0, 14.0, 1.0, 0.0, true); }),
            "lat_deg must be in [-90, 90], got 91");
  EXPECT_EQ(error_of([] { format_rmc("GP", 0.0, 45.0, -181.0, 1.0, 0.0, true); }),
            "lon_deg must be in [-180, 180], got -181");
  EXPECT_EQ(error_of([] { format_rmc("GP", 86400.0, 45.0, 14.0, 1.0, 0.0, true); }),
            "utc_s_of_day must be in [0, 86400), got 86400");
  EXPECT_EQ(error_of([] { format_rmc("GP", 0.0, 45.0, 14.0, -1.0, 0.0, true); }),
            "sog_mps must be in [0, 1000], got -1");
  EXPECT_NE(error_of([] {
              format_rmc("GP", 0.0, 45.0, 14.0, 1.0, 0.0, true, "1225");
            }).find("date_ddmmyy"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              format_rmc("GP", 0.0, 45.0, 14.0, 1.0, std::numeric_limits<double>::infinity(), true);
            }).find("cog_deg must be finite"),
            std::string::npos);
}

TEST(FormatVtg, KnownSentenceAndParsesBack) {
  EXPECT_EQ(format_vtg("GP", 90.04, 5.0, true), nmea_sentence("GPVTG,90.0,T,,M,9.72,N,18.00,K,A"));
  const auto s = std::get<VtgSentence>(parse_ok(format_vtg("GP", 359.99, 2.5, true)));
  ASSERT_TRUE(s.course_over_ground_deg_true.has_value());
  EXPECT_EQ(*s.course_over_ground_deg_true, 0.0);
  EXPECT_FALSE(s.course_over_ground_deg_magnetic.has_value());
  ASSERT_TRUE(s.speed_over_ground_mps.has_value());
  EXPECT_NEAR(*s.speed_over_ground_mps, 2.5, 0.005 * kMpsPerKnot);
  EXPECT_FALSE(s.speed_from_kmh);
  EXPECT_EQ(parse_error(format_vtg("GP", 10.0, 1.0, false)), ParseErrorKind::kInvalid);
  EXPECT_EQ(error_of([] { format_vtg("GP", 10.0, std::nan(""), true); }),
            "sog_mps must be in [0, 1000], got nan");
}

TEST(FormatRpm, KnownSentenceAndParsesBack) {
  EXPECT_EQ(format_rpm("ER", 'S', 0, 1500.04, 12.5, true),
            nmea_sentence("ERRPM,S,0,1500.0,12.5,A"));
  EXPECT_EQ(format_rpm("ER", 'E', 2, -0.04, std::nullopt, true), nmea_sentence("ERRPM,E,2,0.0,,A"));
  const auto s = std::get<RpmSentence>(parse_ok(format_rpm("ER", 'S', 1, -823.26, -40.0, true)));
  EXPECT_EQ(s.talker, "ER");
  EXPECT_EQ(s.source, RpmSource::kShaft);
  EXPECT_EQ(s.number, 1);
  EXPECT_DOUBLE_EQ(s.rpm, -823.3);
  ASSERT_TRUE(s.pitch_percent.has_value());
  EXPECT_DOUBLE_EQ(*s.pitch_percent, -40.0);
  const auto e =
      std::get<RpmSentence>(parse_ok(format_rpm("ER", 'E', 99, 0.0, std::nullopt, true)));
  EXPECT_EQ(e.source, RpmSource::kEngine);
  EXPECT_EQ(e.number, 99);
  EXPECT_FALSE(e.pitch_percent.has_value());
  EXPECT_EQ(parse_error(format_rpm("ER", 'S', 0, 1500.0, std::nullopt, false)),
            ParseErrorKind::kInvalid);
}

TEST(FormatRpm, RejectsBadValuesNamingThem) {
  EXPECT_EQ(error_of([] { format_rpm("ER", 'X', 0, 1.0, std::nullopt, true); }),
            "source must be 'S' (shaft) or 'E' (engine), got 'X'");
  EXPECT_EQ(error_of([] { format_rpm("ER", 'S', 100, 1.0, std::nullopt, true); }),
            "number must be in [0, 99], got 100");
  EXPECT_EQ(error_of([] { format_rpm("ER", 'S', 0, 2e5, std::nullopt, true); }),
            "rpm must be in [-1e+05, 1e+05], got 2e+05");
  EXPECT_EQ(error_of([] { format_rpm("ER", 'S', 0, 1.0, 101.0, true); }),
            "pitch_percent must be in [-100, 100], got 101");
}

TEST(FormatAll, DecoderReadsAStreamOfThemWithoutLoss) {
  std::string stream;
  for (int i = 0; i < 50; ++i) {
    stream += format_hdt("HE", i * 7.3);
    stream += format_rmc("GP", i, 45.0, 14.0, 1.5, i * 7.3, true, "010625");
    stream += format_vtg("GP", i * 7.3, 1.5, true);
    stream += format_rpm("ER", 'S', 0, 1500.0, std::nullopt, true);
  }
  NmeaDecoder decoder(strict());
  EXPECT_EQ(decoder.feed(stream).size(), 200u);
  EXPECT_EQ(decoder.counters().ok, 200u);
  EXPECT_EQ(decoder.counters().total(), 200u);
}

}  // namespace
}  // namespace helmtune::field
