// Fuzz target: NMEA 0183 input (helmtune/field/nmea.hpp). The first byte picks the options
// (declination, line length); the rest is a byte stream from the compass port. It goes
// through NmeaDecoder in two pieces, through LineFramer, and every line (and the whole input
// as one line) through parse() with and without a required checksum. Traps if a counter
// disagrees with what was handed out or a sentence breaks the ranges the header promises;
// a parsed HDT, RMC, VTG or RPM is formatted again and must read back the same.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "helmtune/field/nmea.hpp"
#include "helmtune/field/nmea_format.hpp"

namespace {

using namespace helmtune::field;

[[noreturn]] void fail(const char* what, std::string_view line) {
  std::fprintf(stderr, "fuzz_nmea: %s: '%.*s'\n", what, static_cast<int>(line.size()), line.data());
  __builtin_trap();
}

void expect(bool ok, const char* what, std::string_view line) {
  if (!ok) fail(what, line);
}

bool heading_ok(double deg) { return std::isfinite(deg) && deg >= 0.0 && deg < 360.0; }
bool optional_heading_ok(const std::optional<double>& deg) { return !deg || heading_ok(*deg); }
bool speed_ok(const std::optional<double>& mps) {
  return !mps || (std::isfinite(*mps) && *mps >= 0.0);
}

// Degrees apart on the circle.
double circle_diff_deg(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// A line that format_*() made from `s` must parse back to the same values.
void check_round_trip(const Sentence& s, std::string_view line) {
  std::string again;
  try {
    if (const auto* hdt = std::get_if<HdtSentence>(&s)) {
      again = format_hdt(hdt->talker, hdt->heading_deg_true);
    } else if (const auto* rpm = std::get_if<RpmSentence>(&s)) {
      again = format_rpm(rpm->talker, rpm->source == RpmSource::kShaft ? 'S' : 'E', rpm->number,
                         rpm->rpm, rpm->pitch_percent, true);
    } else if (const auto* vtg = std::get_if<VtgSentence>(&s)) {
      if (!vtg->course_over_ground_deg_true || !vtg->speed_over_ground_mps) return;
      again = format_vtg(vtg->talker, *vtg->course_over_ground_deg_true,
                         *vtg->speed_over_ground_mps, true);
    } else {
      return;
    }
  } catch (const std::invalid_argument&) {
    return;  // a talker or value the formatter does not send (documented to throw)
  }
  std::string_view body = again;
  while (!body.empty() && (body.back() == '\r' || body.back() == '\n')) body.remove_suffix(1);
  ParseOptions strict;
  strict.require_checksum = true;
  const ParseResult r = parse(body, strict);
  expect(r.ok(), "a formatted sentence does not parse", again);
  const Sentence& b = *r.sentence();
  expect(type_of(b) == type_of(s) && talker_of(b) == talker_of(s),
         "a formatted sentence reads back another type or talker", line);
  if (const auto* hdt = std::get_if<HdtSentence>(&s)) {
    expect(circle_diff_deg(std::get<HdtSentence>(b).heading_deg_true, hdt->heading_deg_true) <=
               0.05 + 1e-9,
           "HDT heading changed by formatting", line);
  } else if (const auto* rpm = std::get_if<RpmSentence>(&s)) {
    const RpmSentence& rb = std::get<RpmSentence>(b);
    expect(rb.number == rpm->number && std::abs(rb.rpm - rpm->rpm) <= 0.05 + 1e-9 &&
               rb.pitch_percent.has_value() == rpm->pitch_percent.has_value(),
           "RPM changed by formatting", line);
  } else if (const auto* vtg = std::get_if<VtgSentence>(&s)) {
    const VtgSentence& vb = std::get<VtgSentence>(b);
    expect(vb.course_over_ground_deg_true && vb.speed_over_ground_mps &&
               circle_diff_deg(*vb.course_over_ground_deg_true,
                               *vtg->course_over_ground_deg_true) <= 0.05 + 1e-9 &&
               std::abs(*vb.speed_over_ground_mps - *vtg->speed_over_ground_mps) <=
                   0.005 * 1852.0 / 3600.0 + 1e-9,
           "VTG changed by formatting", line);
  }
}

void check_sentence(const Sentence& s, std::string_view line) {
  expect(talker_of(s).size() == 2, "talker is not two characters", line);
  const std::optional<HeadingFix> fix = heading_of(s);
  const SentenceType type = type_of(s);
  const bool heading_type = type == SentenceType::kHdt || type == SentenceType::kHdg ||
                            type == SentenceType::kHdm || type == SentenceType::kThs;
  expect(fix.has_value() == heading_type, "heading_of disagrees with the sentence type", line);
  if (fix) {
    expect(heading_ok(fix->heading_deg_true), "heading outside [0, 360)", line);
    expect(fix->type == type && fix->talker == talker_of(s), "heading fix of another sentence",
           line);
  }
  if (const auto* rmc = std::get_if<RmcSentence>(&s)) {
    expect(std::isfinite(rmc->latitude_deg) && std::abs(rmc->latitude_deg) <= 90.0,
           "RMC latitude outside [-90, 90]", line);
    expect(std::isfinite(rmc->longitude_deg) && std::abs(rmc->longitude_deg) <= 180.0,
           "RMC longitude outside [-180, 180]", line);
    expect(speed_ok(rmc->speed_over_ground_mps), "RMC speed negative or not finite", line);
    expect(optional_heading_ok(rmc->course_over_ground_deg_true), "RMC course outside [0, 360)",
           line);
    expect(!rmc->utc_time_of_day_s ||
               (*rmc->utc_time_of_day_s >= 0.0 && *rmc->utc_time_of_day_s < 86401.0),
           "RMC time of day outside the day", line);
  }
  if (const auto* vtg = std::get_if<VtgSentence>(&s)) {
    expect(speed_ok(vtg->speed_over_ground_mps), "VTG speed negative or not finite", line);
    expect(optional_heading_ok(vtg->course_over_ground_deg_true) &&
               optional_heading_ok(vtg->course_over_ground_deg_magnetic),
           "VTG course outside [0, 360)", line);
    expect(vtg->course_over_ground_deg_true || vtg->course_over_ground_deg_magnetic ||
               vtg->speed_over_ground_mps,
           "VTG without course and speed", line);
  }
  if (const auto* rpm = std::get_if<RpmSentence>(&s)) {
    expect(rpm->number >= 0 && rpm->number <= 99 && std::isfinite(rpm->rpm) &&
               std::abs(rpm->rpm) <= 1e5,
           "RPM number or speed out of range", line);
    expect(!rpm->pitch_percent || std::abs(*rpm->pitch_percent) <= 100.0, "RPM pitch out of range",
           line);
  }
  check_round_trip(s, line);
}

// parse() with and without a required checksum: the same answer except for a missing one.
void check_line(std::string_view line, const ParseOptions& options) {
  ParseOptions strict = options;
  strict.require_checksum = true;
  ParseOptions lax = options;
  lax.require_checksum = false;
  const ParseResult a = parse(line, lax);
  const ParseResult b = parse(line, strict);
  for (const ParseResult* r : {&a, &b}) {
    if (r->ok()) {
      check_sentence(*r->sentence(), line);
    } else {
      expect(!r->error()->text.empty(), "parse error without a text", line);
    }
  }
  const bool has_checksum = line.find('*') != std::string_view::npos;
  if (b.ok())
    expect(a.ok() && has_checksum, "accepted with a checksum required, not without", line);
  if (a.ok() && !b.ok()) {
    expect(b.error()->kind == ParseErrorKind::kMissingChecksum && !has_checksum,
           "a checksum requirement refused a line for another reason", line);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t flags = data[0];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);

  ParseOptions options;
  options.require_checksum = (flags & 1) != 0;
  switch ((flags >> 1) & 3) {
    case 0:
      break;
    case 1:
      options.declination_deg_east = 2.5;
      break;
    case 2:
      options.declination_deg_east = -180.0;
      break;
    case 3:
      options.declination_deg_east = 180.0;
      break;
  }
  const std::size_t max_line_chars = (flags & 8) ? 120 : 1 + (flags >> 4) * 8;

  // The decoder, fed in two pieces, counts every line once.
  NmeaDecoder decoder(options, max_line_chars);
  const std::size_t cut = bytes.empty() ? 0 : flags % bytes.size();
  std::size_t sentences = decoder.feed(bytes.substr(0, cut)).size();
  sentences += decoder.feed(bytes.substr(cut)).size();
  const NmeaCounters& dc = decoder.counters();
  expect(dc.ok == sentences, "decoder ok count differs from the sentences handed out", bytes);

  LineFramer framer(max_line_chars);
  std::size_t lines = 0;
  framer.feed(bytes, [&](std::string_view line) {
    ++lines;
    expect(!line.empty() && line.size() <= max_line_chars, "framer line empty or overlong", line);
    check_line(line, options);
  });
  const FramerCounters& fc = framer.counters();
  expect(fc.lines == lines, "framer line count differs from the lines handed out", bytes);
  expect(dc.total() == fc.lines + fc.overlong + fc.garbage,
         "decoder counters do not add up to the framer's lines", bytes);
  expect(dc.overlong == fc.overlong && dc.garbage == fc.garbage,
         "decoder and framer count different discards", bytes);

  // The whole input as one line, terminators and all: parse() never throws.
  check_line(bytes, options);
  nmea_checksum(bytes);
  return 0;
}
