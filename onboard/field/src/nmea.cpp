#include "helmtune/field/nmea.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace helmtune::field {
namespace {

constexpr std::size_t kQuoteChars = 60;
constexpr double kMpsPerKnot = 1852.0 / 3600.0;
constexpr double kMpsPerKmh = 1.0 / 3.6;

bool printable(unsigned char c) { return c >= 0x20 && c <= 0x7e; }

std::string hex_byte(unsigned char c) {
  constexpr char kDigits[] = "0123456789ABCDEF";
  return {kDigits[c >> 4], kDigits[c & 0x0f]};
}

// The start of `text`, non-printable bytes written as \xNN, "..." if cut.
std::string quote(std::string_view text) {
  std::string q;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i == kQuoteChars) {
      q += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (printable(c)) {
      q.push_back(text[i]);
    } else {
      q += "\\x" + hex_byte(c);
    }
  }
  return q;
}

// [0, 360)
double wrap_360(double angle_deg) {
  double a = std::fmod(angle_deg, 360.0);
  if (a < 0.0) a += 360.0;
  if (a >= 360.0) a = 0.0;
  return a;
}

// Thrown inside parse() only, where it becomes a ParseError.
struct LineError {
  ParseErrorKind kind;
  std::string text;
};

[[noreturn]] void fail(ParseErrorKind kind, std::string text) {
  throw LineError{kind, std::move(text)};
}

// A decimal number as NMEA writes it: an optional sign, digits, at most one point.
std::optional<double> to_number(std::string_view s) {
  std::size_t i = 0;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) i = 1;
  bool digit = false;
  bool point = false;
  for (std::size_t k = i; k < s.size(); ++k) {
    if (s[k] >= '0' && s[k] <= '9') {
      digit = true;
    } else if (s[k] == '.' && !point) {
      point = true;
    } else {
      return std::nullopt;
    }
  }
  if (!digit) return std::nullopt;
  const std::string_view unsigned_part = s.substr(i);
  double value = 0.0;
  const auto [end, ec] =
      std::from_chars(unsigned_part.data(), unsigned_part.data() + unsigned_part.size(), value);
  if (ec != std::errc() || end != unsigned_part.data() + unsigned_part.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return s[0] == '-' ? -value : value;
}

std::string format_number(double value) {
  std::string s = std::to_string(value);
  while (s.size() > 1 && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

// The data fields of one sentence, numbered from 1 after the address.
class Fields {
 public:
  Fields(std::string_view type, std::vector<std::string_view> fields)
      : type_(type), fields_(std::move(fields)) {}

  std::size_t count() const { return fields_.size() - 1; }
  std::string_view operator[](std::size_t n) const { return fields_[n]; }
  bool empty(std::size_t n) const { return fields_[n].empty(); }

  void expect_count(std::size_t min, std::size_t max) const {
    if (count() >= min && count() <= max) return;
    std::string expected = std::to_string(min);
    if (max != min) expected += " to " + std::to_string(max);
    fail(ParseErrorKind::kUnparsable, prefix() + std::to_string(count()) +
                                          (count() == 1 ? " field" : " fields") + ", expected " +
                                          expected);
  }

  [[noreturn]] void bad(std::size_t n, const std::string& why) const {
    fail(ParseErrorKind::kUnparsable,
         prefix() + "field " + std::to_string(n) + " '" + std::string(fields_[n]) + "' " + why);
  }
  [[noreturn]] void invalid(const std::string& why) const {
    fail(ParseErrorKind::kInvalid, prefix() + why);
  }

  // Field n as a number in [min, max]; nullopt if empty.
  std::optional<double> number(std::size_t n, double min, double max) const {
    if (empty(n)) return std::nullopt;
    const std::optional<double> v = to_number(fields_[n]);
    if (!v) bad(n, "is not a number");
    if (*v < min || *v > max) {
      bad(n, "is out of range [" + format_number(min) + ", " + format_number(max) + "]");
    }
    return v;
  }

  // Field n as one of the letters in `allowed`; '\0' if empty.
  char letter(std::size_t n, std::string_view allowed) const {
    if (empty(n)) return '\0';
    if (fields_[n].size() != 1 || allowed.find(fields_[n][0]) == std::string_view::npos) {
      std::string choices;
      for (std::size_t i = 0; i < allowed.size(); ++i) {
        if (i > 0) choices += i + 1 == allowed.size() ? " or " : ", ";
        choices.push_back(allowed[i]);
      }
      bad(n, "must be " + choices);
    }
    return fields_[n][0];
  }

  // A unit letter: `unit` or empty.
  void unit(std::size_t n, char symbol) const { letter(n, std::string_view(&symbol, 1)); }

  // A heading field in [0, 360]; an empty one is invalid data.
  double heading_deg(std::size_t n, const std::string& what) const {
    const std::optional<double> v = number(n, 0.0, 360.0);
    if (!v) invalid(what + " empty");
    return *v;
  }

  // A deviation or variation with its E/W letter, east positive; nullopt if the value is empty.
  std::optional<double> east_deg(std::size_t n) const {
    const std::optional<double> v = number(n, 0.0, 180.0);
    const char side = letter(n + 1, "EW");
    if (!v) return std::nullopt;
    if (side == '\0') bad(n + 1, "must be E or W");
    return side == 'E' ? *v : -*v;
  }

  // ddmm.mm (latitude) or dddmm.mm (longitude) with its hemisphere letter, as signed degrees.
  double position_deg(std::size_t n, bool latitude) const {
    const std::string what = latitude ? "latitude" : "longitude";
    if (empty(n)) invalid(what + " empty");
    const std::optional<double> v = to_number(fields_[n]);
    if (!v || fields_[n][0] == '-' || fields_[n][0] == '+') bad(n, "is not a " + what);
    const double degrees = std::floor(*v / 100.0);
    const double minutes = *v - 100.0 * degrees;
    if (minutes >= 60.0) bad(n, "has minutes of 60 or more");
    const double value = degrees + minutes / 60.0;
    if (value > (latitude ? 90.0 : 180.0)) {
      bad(n, "is beyond " + std::string(latitude ? "90" : "180") + " degrees");
    }
    const char side = letter(n + 1, latitude ? "NS" : "EW");
    if (side == '\0') bad(n + 1, latitude ? "must be N or S" : "must be E or W");
    return side == 'S' || side == 'W' ? -value : value;
  }

  // hhmmss[.ss] as seconds since midnight; nullopt if empty.
  std::optional<double> time_of_day_s(std::size_t n) const {
    const std::string_view s = fields_[n];
    if (s.empty()) return std::nullopt;
    if (s.size() < 6) bad(n, "is not a time hhmmss");
    int hms[3] = {0, 0, 0};
    for (std::size_t i = 0; i < 6; ++i) {
      if (s[i] < '0' || s[i] > '9') bad(n, "is not a time hhmmss");
      hms[i / 2] = hms[i / 2] * 10 + (s[i] - '0');
    }
    const std::optional<double> seconds = to_number(s.substr(4));
    if (!seconds || s[4] == '-' || s[4] == '+') bad(n, "is not a time hhmmss");
    if (hms[0] > 23 || hms[1] > 59 || *seconds >= 61.0) bad(n, "is not a time of day");
    return 3600.0 * hms[0] + 60.0 * hms[1] + *seconds;
  }

 private:
  std::string prefix() const { return std::string(type_) + ": "; }

  std::string_view type_;
  std::vector<std::string_view> fields_;  // [0] is the address
};

std::optional<GnssMode> gnss_mode(const Fields& f, std::size_t n) {
  if (f.count() < n) return std::nullopt;
  switch (f.letter(n, "ADEFMNPRS")) {
    case 'A':
      return GnssMode::kAutonomous;
    case 'D':
      return GnssMode::kDifferential;
    case 'E':
      return GnssMode::kEstimated;
    case 'F':
      return GnssMode::kFloatRtk;
    case 'M':
      return GnssMode::kManual;
    case 'P':
      return GnssMode::kPrecise;
    case 'R':
      return GnssMode::kRtk;
    case 'S':
      return GnssMode::kSimulator;
    case 'N':
      f.invalid("mode N, data not valid");
    default:
      return std::nullopt;
  }
}

Sentence parse_hdt(const Fields& f, std::string talker) {
  f.expect_count(2, 2);
  f.unit(2, 'T');
  HdtSentence s;
  s.talker = std::move(talker);
  s.heading_deg_true = wrap_360(f.heading_deg(1, "heading"));
  return s;
}

Sentence parse_hdg(const Fields& f, std::string talker, const ParseOptions& options) {
  f.expect_count(5, 5);
  HdgSentence s;
  s.talker = std::move(talker);
  s.sensor_heading_deg = f.heading_deg(1, "magnetic sensor heading");
  s.deviation_deg_east = f.east_deg(2);
  s.variation_deg_east = f.east_deg(4);
  if (s.variation_deg_east) {
    s.variation_used_deg_east = *s.variation_deg_east;
  } else if (options.declination_deg_east) {
    s.variation_used_deg_east = *options.declination_deg_east;
    s.variation_from_config = true;
  } else {
    s.magnetic_only = true;
  }
  s.heading_deg_true = wrap_360(s.sensor_heading_deg + s.deviation_deg_east.value_or(0.0) +
                                s.variation_used_deg_east);
  return s;
}

Sentence parse_hdm(const Fields& f, std::string talker, const ParseOptions& options) {
  f.expect_count(2, 2);
  f.unit(2, 'M');
  HdmSentence s;
  s.talker = std::move(talker);
  s.heading_deg_magnetic = f.heading_deg(1, "heading");
  s.magnetic_only = !options.declination_deg_east.has_value();
  s.heading_deg_true =
      wrap_360(s.heading_deg_magnetic + options.declination_deg_east.value_or(0.0));
  return s;
}

Sentence parse_ths(const Fields& f, std::string talker) {
  f.expect_count(2, 2);
  ThsSentence s;
  s.talker = std::move(talker);
  switch (f.letter(2, "AEMSV")) {
    case 'A':
      s.mode = HeadingMode::kAutonomous;
      break;
    case 'E':
      s.mode = HeadingMode::kEstimated;
      break;
    case 'M':
      s.mode = HeadingMode::kManual;
      break;
    case 'S':
      s.mode = HeadingMode::kSimulator;
      break;
    case 'V':
      f.invalid("mode V, data not valid");
    default:
      f.invalid("mode empty");
  }
  s.heading_deg_true = wrap_360(f.heading_deg(1, "heading"));
  return s;
}

Sentence parse_rmc(const Fields& f, std::string talker) {
  f.expect_count(11, 13);
  switch (f.letter(2, "AV")) {
    case 'A':
      break;
    case 'V':
      f.invalid("status V, navigation receiver warning");
    default:
      f.invalid("status empty");
  }
  RmcSentence s;
  s.talker = std::move(talker);
  s.mode = gnss_mode(f, 12);
  s.utc_time_of_day_s = f.time_of_day_s(1);
  s.latitude_deg = f.position_deg(3, true);
  s.longitude_deg = f.position_deg(5, false);
  if (const auto knots = f.number(7, 0.0, 1e4)) s.speed_over_ground_mps = *knots * kMpsPerKnot;
  if (const auto cog = f.number(8, 0.0, 360.0)) s.course_over_ground_deg_true = wrap_360(*cog);
  f.number(10, 0.0, 180.0);
  f.letter(11, "EW");
  return s;
}

Sentence parse_vtg(const Fields& f, std::string talker) {
  f.expect_count(8, 9);
  VtgSentence s;
  s.talker = std::move(talker);
  s.mode = gnss_mode(f, 9);
  if (const auto c = f.number(1, 0.0, 360.0)) s.course_over_ground_deg_true = wrap_360(*c);
  f.unit(2, 'T');
  if (const auto c = f.number(3, 0.0, 360.0)) s.course_over_ground_deg_magnetic = wrap_360(*c);
  f.unit(4, 'M');
  const std::optional<double> knots = f.number(5, 0.0, 1e4);
  f.unit(6, 'N');
  const std::optional<double> kmh = f.number(7, 0.0, 2e4);
  f.unit(8, 'K');
  if (knots) {
    s.speed_over_ground_mps = *knots * kMpsPerKnot;
  } else if (kmh) {
    s.speed_over_ground_mps = *kmh * kMpsPerKmh;
    s.speed_from_kmh = true;
  }
  if (!s.course_over_ground_deg_true && !s.course_over_ground_deg_magnetic &&
      !s.speed_over_ground_mps) {
    f.invalid("no course and no speed");
  }
  return s;
}

Sentence parse_rpm(const Fields& f, std::string talker) {
  f.expect_count(5, 5);
  switch (f.letter(5, "AV")) {
    case 'A':
      break;
    case 'V':
      f.invalid("status V, data not valid");
    default:
      f.invalid("status empty");
  }
  RpmSentence s;
  s.talker = std::move(talker);
  switch (f.letter(1, "SE")) {
    case 'S':
      s.source = RpmSource::kShaft;
      break;
    case 'E':
      s.source = RpmSource::kEngine;
      break;
    default:
      f.bad(1, "must be S or E");
  }
  const std::string_view number = f[2];
  if (number.empty() || number.size() > 2 ||
      number.find_first_not_of("0123456789") != std::string_view::npos) {
    f.bad(2, "is not a shaft or engine number 0 to 99");
  }
  s.number = std::stoi(std::string(number));
  const std::optional<double> rpm = f.number(3, -1e5, 1e5);
  if (!rpm) f.invalid("speed empty");
  s.rpm = *rpm;
  s.pitch_percent = f.number(4, -100.0, 100.0);
  return s;
}

bool upper_or_digit(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

Sentence parse_checked(std::string_view line, const ParseOptions& options) {
  if (line.empty()) fail(ParseErrorKind::kUnparsable, "empty line");
  if (line[0] != '$' && line[0] != '!') {
    fail(ParseErrorKind::kUnparsable, "line does not start with '$' or '!'");
  }
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (!printable(c)) {
      fail(ParseErrorKind::kUnparsable, "byte 0x" + hex_byte(c) + " at column " +
                                            std::to_string(i + 1) + " is not printable ASCII");
    }
  }
  const std::size_t star = line.find('*');
  const std::string_view body =
      line.substr(1, star == std::string_view::npos ? line.npos : star - 1);
  if (star != std::string_view::npos) {
    const std::string_view hex = line.substr(star + 1);
    unsigned given = 0;
    const auto [end, ec] = std::from_chars(hex.data(), hex.data() + hex.size(), given, 16);
    if (hex.size() != 2 || ec != std::errc() || end != hex.data() + hex.size()) {
      fail(ParseErrorKind::kBadChecksum,
           "checksum '*" + std::string(hex) + "' is not two hex digits");
    }
    const std::uint8_t computed = nmea_checksum(line);
    if (given != computed) {
      fail(ParseErrorKind::kBadChecksum, "checksum *" +
                                             hex_byte(static_cast<unsigned char>(given)) +
                                             " given, *" + hex_byte(computed) + " computed");
    }
  } else if (options.require_checksum) {
    fail(ParseErrorKind::kMissingChecksum, "no checksum *hh, and one is required");
  }

  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t comma = body.find(',', start);
    fields.push_back(body.substr(start, comma == body.npos ? body.npos : comma - start));
    if (comma == body.npos) break;
    start = comma + 1;
  }
  const std::string_view address = fields[0];
  if (line[0] == '!') {
    fail(ParseErrorKind::kUnsupported,
         "encapsulated sentence '!" + std::string(address) + "' is not handled");
  }
  if (!address.empty() && address[0] == 'P') {
    fail(ParseErrorKind::kUnsupported,
         "proprietary sentence '" + std::string(address) + "' is not handled");
  }
  bool address_ok = address.size() == 5 && address[0] >= 'A' && address[0] <= 'Z';
  for (std::size_t i = 1; address_ok && i < address.size(); ++i) {
    address_ok = i < 2 ? upper_or_digit(address[i]) : address[i] >= 'A' && address[i] <= 'Z';
  }
  if (!address_ok) {
    fail(ParseErrorKind::kUnparsable,
         "address '" + std::string(address) + "' is not a talker id and a sentence type");
  }
  std::string talker(address.substr(0, 2));
  const std::string_view type = address.substr(2);
  const Fields f(type, std::move(fields));
  if (type == "HDT") return parse_hdt(f, std::move(talker));
  if (type == "HDG") return parse_hdg(f, std::move(talker), options);
  if (type == "HDM") return parse_hdm(f, std::move(talker), options);
  if (type == "THS") return parse_ths(f, std::move(talker));
  if (type == "RMC") return parse_rmc(f, std::move(talker));
  if (type == "VTG") return parse_vtg(f, std::move(talker));
  if (type == "RPM") return parse_rpm(f, std::move(talker));
  fail(ParseErrorKind::kUnsupported, "sentence '" + std::string(address) + "' is not handled");
}

}  // namespace

// ---- LineFramer -------------------------------------------------------------------------------

LineFramer::LineFramer(std::size_t max_line_chars) : max_line_chars_(max_line_chars) {
  if (max_line_chars_ == 0) throw std::invalid_argument("max_line_chars must be > 0, got 0");
  line_.reserve(max_line_chars_);
}

std::vector<std::string> LineFramer::feed(std::string_view bytes) {
  std::vector<std::string> lines;
  feed(bytes, [&lines](std::string_view line) { lines.emplace_back(line); });
  return lines;
}

void LineFramer::feed(std::string_view bytes,
                      const std::function<void(std::string_view line)>& on_line) {
  for (const char ch : bytes) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\r' || c == '\n') {
      if (line_chars_ > 0) end_line(on_line);
      continue;
    }
    if ((c == '$' || c == '!') && line_chars_ > 0) {
      if (fault_ == Fault::kNone) {
        fault_ = Fault::kCutOff;
        fault_byte_ = c;
        fault_column_ = line_chars_ + 1;
      }
      end_line(on_line);
    }
    ++line_chars_;
    if (fault_ == Fault::kNone) {
      if (!printable(c)) {
        fault_ = Fault::kNonPrintable;
      } else if (line_chars_ == 1 && c != '$' && c != '!') {
        fault_ = Fault::kBadStart;
      } else if (line_chars_ > max_line_chars_) {
        fault_ = Fault::kOverlong;
      }
      if (fault_ != Fault::kNone) {
        fault_byte_ = c;
        fault_column_ = line_chars_;
      }
    }
    if (line_.size() < max_line_chars_) line_.push_back(ch);
  }
}

void LineFramer::end_line(const std::function<void(std::string_view line)>& on_line) {
  const Fault fault = fault_;
  const std::string q = quote(line_);
  if (fault == Fault::kOverlong) {
    ++counters_.overlong;
    last_discard_ = "line longer than " + std::to_string(max_line_chars_) +
                    " characters discarded: '" + q + "'";
  } else if (fault == Fault::kNonPrintable) {
    ++counters_.garbage;
    last_discard_ = "line with byte 0x" + hex_byte(fault_byte_) + " at column " +
                    std::to_string(fault_column_) + " discarded: '" + q + "'";
  } else if (fault == Fault::kBadStart) {
    ++counters_.garbage;
    last_discard_ = "line not starting with '$' or '!' discarded: '" + q + "'";
  } else if (fault == Fault::kCutOff) {
    ++counters_.garbage;
    last_discard_ = "line cut off by a new '" + std::string(1, static_cast<char>(fault_byte_)) +
                    "' at column " + std::to_string(fault_column_) + " discarded: '" + q + "'";
  } else {
    ++counters_.lines;
  }
  std::string line = std::move(line_);
  line_.clear();
  line_.reserve(max_line_chars_);
  line_chars_ = 0;
  fault_ = Fault::kNone;
  if (fault == Fault::kNone && on_line) on_line(line);
}

// ---- Sentences --------------------------------------------------------------------------------

const char* to_string(SentenceType type) {
  switch (type) {
    case SentenceType::kHdt:
      return "HDT";
    case SentenceType::kHdg:
      return "HDG";
    case SentenceType::kHdm:
      return "HDM";
    case SentenceType::kThs:
      return "THS";
    case SentenceType::kRmc:
      return "RMC";
    case SentenceType::kVtg:
      return "VTG";
    case SentenceType::kRpm:
      return "RPM";
  }
  return "?";
}

const char* to_string(HeadingMode mode) {
  switch (mode) {
    case HeadingMode::kAutonomous:
      return "autonomous";
    case HeadingMode::kEstimated:
      return "estimated";
    case HeadingMode::kManual:
      return "manual";
    case HeadingMode::kSimulator:
      return "simulator";
  }
  return "?";
}

const char* to_string(GnssMode mode) {
  switch (mode) {
    case GnssMode::kAutonomous:
      return "autonomous";
    case GnssMode::kDifferential:
      return "differential";
    case GnssMode::kEstimated:
      return "estimated";
    case GnssMode::kFloatRtk:
      return "float RTK";
    case GnssMode::kManual:
      return "manual";
    case GnssMode::kPrecise:
      return "precise";
    case GnssMode::kRtk:
      return "RTK";
    case GnssMode::kSimulator:
      return "simulator";
  }
  return "?";
}

SentenceType type_of(const Sentence& sentence) {
  // The variant's alternatives are in the order of SentenceType.
  return static_cast<SentenceType>(sentence.index());
}

const std::string& talker_of(const Sentence& sentence) {
  return std::visit([](const auto& s) -> const std::string& { return s.talker; }, sentence);
}

std::optional<HeadingFix> heading_of(const Sentence& sentence) {
  HeadingFix fix;
  fix.type = type_of(sentence);
  fix.talker = talker_of(sentence);
  if (const auto* s = std::get_if<HdtSentence>(&sentence)) {
    fix.heading_deg_true = s->heading_deg_true;
  } else if (const auto* g = std::get_if<HdgSentence>(&sentence)) {
    fix.heading_deg_true = g->heading_deg_true;
    fix.magnetic_only = g->magnetic_only;
    fix.declination_from_config = g->variation_from_config;
  } else if (const auto* m = std::get_if<HdmSentence>(&sentence)) {
    fix.heading_deg_true = m->heading_deg_true;
    fix.magnetic_only = m->magnetic_only;
    fix.declination_from_config = !m->magnetic_only;
  } else if (const auto* t = std::get_if<ThsSentence>(&sentence)) {
    fix.heading_deg_true = t->heading_deg_true;
  } else {
    return std::nullopt;
  }
  return fix;
}

// ---- Parsing ----------------------------------------------------------------------------------

void check(const ParseOptions& options) {
  if (options.declination_deg_east) {
    const double d = *options.declination_deg_east;
    if (!std::isfinite(d) || d < -180.0 || d > 180.0) {
      throw std::invalid_argument("declination_deg_east must be in [-180, 180], got " +
                                  format_number(d));
    }
  }
}

const char* to_string(ParseErrorKind kind) {
  switch (kind) {
    case ParseErrorKind::kBadChecksum:
      return "bad_checksum";
    case ParseErrorKind::kMissingChecksum:
      return "missing_checksum";
    case ParseErrorKind::kUnparsable:
      return "unparsable";
    case ParseErrorKind::kUnsupported:
      return "unsupported";
    case ParseErrorKind::kInvalid:
      return "invalid";
  }
  return "?";
}

std::uint8_t nmea_checksum(std::string_view line) {
  std::uint8_t sum = 0;
  const std::size_t start = !line.empty() && (line[0] == '$' || line[0] == '!') ? 1 : 0;
  for (std::size_t i = start; i < line.size() && line[i] != '*'; ++i) {
    sum = static_cast<std::uint8_t>(sum ^ static_cast<unsigned char>(line[i]));
  }
  return sum;
}

ParseResult parse(std::string_view line, const ParseOptions& options) {
  check(options);
  try {
    return ParseResult{parse_checked(line, options)};
  } catch (const LineError& e) {
    return ParseResult{ParseError{e.kind, e.text}};
  }
}

// ---- NmeaDecoder ------------------------------------------------------------------------------

NmeaDecoder::NmeaDecoder(ParseOptions options, std::size_t max_line_chars)
    : options_(std::move(options)), framer_(max_line_chars) {
  check(options_);
}

std::vector<Sentence> NmeaDecoder::feed(std::string_view bytes) {
  std::vector<Sentence> sentences;
  // A line the framer discarded before the current one is the latest problem so far.
  const auto take_discards = [this] {
    const FramerCounters& fc = framer_.counters();
    if (fc.overlong != counters_.overlong || fc.garbage != counters_.garbage) {
      counters_.overlong = fc.overlong;
      counters_.garbage = fc.garbage;
      counters_.last_error = framer_.last_discard();
    }
  };
  framer_.feed(bytes, [&](std::string_view line) {
    take_discards();
    ParseResult r = parse(line, options_);
    if (Sentence* s = std::get_if<Sentence>(&r.value)) {
      ++counters_.ok;
      sentences.push_back(std::move(*s));
      return;
    }
    const ParseError& e = *r.error();
    switch (e.kind) {
      case ParseErrorKind::kBadChecksum:
        ++counters_.bad_checksum;
        break;
      case ParseErrorKind::kMissingChecksum:
        ++counters_.missing_checksum;
        break;
      case ParseErrorKind::kUnparsable:
        ++counters_.unparsable;
        break;
      case ParseErrorKind::kUnsupported:
        ++counters_.unsupported;
        return;
      case ParseErrorKind::kInvalid:
        ++counters_.invalid;
        break;
    }
    counters_.last_error = e.text + " in '" + quote(line) + "'";
  });
  take_discards();
  return sentences;
}

}  // namespace helmtune::field
