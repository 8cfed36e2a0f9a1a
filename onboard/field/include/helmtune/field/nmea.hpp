// NMEA 0183 input from the vessel's own sensors: a heading sensor (HDT, HDG, HDM, THS), a GNSS
// receiver (RMC, VTG) and the propeller (RPM). Bytes from a serial line go through LineFramer
// into lines, parse() turns one line into a sentence or an error, NmeaDecoder does both and
// counts what it saw. Nothing here throws on input: bad bytes and bad lines are counted.
//
// Units: headings and courses in degrees (NMEA's own unit, at the edge of the system), speeds in
// m/s, positions in signed degrees (north and east positive), time of day in seconds.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace helmtune::field {

// ---- Lines ------------------------------------------------------------------------------------

struct FramerCounters {
  std::uint64_t lines = 0;     // lines handed out by feed()
  std::uint64_t overlong = 0;  // lines longer than max_line_chars, discarded
  std::uint64_t garbage = 0;   // lines with a non-printable byte or a wrong first character
};

// Splits a byte stream into lines. A line ends at LF, CR, CRLF or LFCR (any run of CR and LF:
// empty lines are skipped, not counted). A '$' or '!' always starts a new line, since NMEA
// reserves both for the start of a sentence: the bytes before it (a sentence cut off by noise)
// end as a garbage line, so that a sentence right after binary noise is not lost.
// Every other line is counted once, in exactly one of the counters: it is handed out, or
// discarded as overlong (more than max_line_chars characters, terminators not included), or
// discarded as garbage (a byte outside printable ASCII 0x20..0x7e, or a first character other
// than '$' or '!'). The first fault in a line decides. A line not yet ended stays pending across
// feed() calls; memory is bounded by max_line_chars.
class LineFramer {
 public:
  // NMEA 0183 allows 82 characters including "\r\n"; the default leaves room for devices that
  // exceed it. Throws std::invalid_argument for 0.
  explicit LineFramer(std::size_t max_line_chars = 120);

  // The complete, good lines found in `bytes` (without their terminators), in order.
  std::vector<std::string> feed(std::string_view bytes);
  // The same, calling on_line for each good line as it ends (counters and last_discard() are
  // up to date at each call).
  void feed(std::string_view bytes, const std::function<void(std::string_view line)>& on_line);

  const FramerCounters& counters() const { return counters_; }
  std::size_t max_line_chars() const { return max_line_chars_; }
  // Why the last discarded line was discarded, quoting its start; empty if none was.
  const std::string& last_discard() const { return last_discard_; }

 private:
  enum class Fault { kNone, kOverlong, kNonPrintable, kBadStart, kCutOff };
  void end_line(const std::function<void(std::string_view line)>& on_line);

  std::size_t max_line_chars_;
  std::string line_;            // the pending line, at most max_line_chars_ bytes kept
  std::size_t line_chars_ = 0;  // its length, counted past the bytes kept
  Fault fault_ = Fault::kNone;
  unsigned char fault_byte_ = 0;
  std::size_t fault_column_ = 0;  // 1-based
  FramerCounters counters_;
  std::string last_discard_;
};

// ---- Sentences --------------------------------------------------------------------------------

enum class SentenceType { kHdt, kHdg, kHdm, kThs, kRmc, kVtg, kRpm };
const char* to_string(SentenceType type);  // "HDT", "HDG", ...

// THS mode indicator (V, data not valid, is an error and never reaches a ThsSentence).
enum class HeadingMode {
  kAutonomous,  // A
  kEstimated,   // E, dead reckoning
  kManual,      // M
  kSimulator,   // S
};
const char* to_string(HeadingMode mode);  // "autonomous", ...

// GNSS mode indicator of RMC and VTG (NMEA 2.3 and later; N, data not valid, is an error).
enum class GnssMode {
  kAutonomous,    // A
  kDifferential,  // D
  kEstimated,     // E, dead reckoning
  kFloatRtk,      // F
  kManual,        // M
  kPrecise,       // P
  kRtk,           // R, real-time kinematic
  kSimulator,     // S
};
const char* to_string(GnssMode mode);

enum class RpmSource { kShaft, kEngine };  // S, E

// $--HDT,x.x,T: true heading.
struct HdtSentence {
  std::string talker;             // e.g. "HE", "GP"
  double heading_deg_true = 0.0;  // [0, 360)
};

// $--HDG,x.x,x.x,a,x.x,a: magnetic sensor heading, deviation E/W, variation E/W.
// heading_deg_true = sensor + deviation + variation (east positive). An empty deviation counts
// as 0 (a compensated sensor); an empty variation is replaced by the configured declination
// (variation_from_config); without either the heading is magnetic (magnetic_only).
struct HdgSentence {
  std::string talker;
  double sensor_heading_deg = 0.0;           // as sent, before deviation
  std::optional<double> deviation_deg_east;  // as sent; empty field: nullopt
  std::optional<double> variation_deg_east;  // as sent; empty field: nullopt
  double variation_used_deg_east = 0.0;      // from the sentence or the configuration, or 0
  bool variation_from_config = false;
  bool magnetic_only = false;
  double heading_deg_true = 0.0;  // [0, 360); magnetic if magnetic_only
};

// $--HDM,x.x,M: magnetic heading; true = magnetic + configured declination.
struct HdmSentence {
  std::string talker;
  double heading_deg_magnetic = 0.0;
  bool magnetic_only = false;     // no declination configured
  double heading_deg_true = 0.0;  // [0, 360); magnetic if magnetic_only
};

// $--THS,x.x,a: true heading and mode.
struct ThsSentence {
  std::string talker;
  double heading_deg_true = 0.0;  // [0, 360)
  HeadingMode mode = HeadingMode::kAutonomous;
};

// $--RMC,hhmmss.ss,A,llll.ll,a,yyyyy.yy,a,x.x,x.x,ddmmyy,x.x,a[,a[,a]]: position, speed and
// course over ground. Status V or mode N is an error (invalid). 11 to 13 fields.
struct RmcSentence {
  std::string talker;
  std::optional<double> utc_time_of_day_s;  // seconds since 00:00 UTC
  double latitude_deg = 0.0;                // north positive
  double longitude_deg = 0.0;               // east positive
  std::optional<double> speed_over_ground_mps;
  std::optional<double> course_over_ground_deg_true;  // [0, 360)
  std::optional<GnssMode> mode;                       // absent before NMEA 2.3
};

// $--VTG,x.x,T,x.x,M,x.x,N,x.x,K[,a]: course and speed over ground. The speed comes from the
// knots field, from the km/h field if that is empty. Mode N is an error (invalid).
struct VtgSentence {
  std::string talker;
  std::optional<double> course_over_ground_deg_true;      // [0, 360)
  std::optional<double> course_over_ground_deg_magnetic;  // [0, 360)
  std::optional<double> speed_over_ground_mps;
  bool speed_from_kmh = false;
  std::optional<GnssMode> mode;
};

// $--RPM,a,x,x.x,x.x,A: shaft or engine speed and propeller pitch. Status V is an error.
struct RpmSentence {
  std::string talker;
  RpmSource source = RpmSource::kShaft;
  int number = 0;                       // 0 single or centre line, odd starboard, even port
  double rpm = 0.0;                     // negative: counter-clockwise
  std::optional<double> pitch_percent;  // of maximum, negative astern
};

using Sentence = std::variant<HdtSentence, HdgSentence, HdmSentence, ThsSentence, RmcSentence,
                              VtgSentence, RpmSentence>;

SentenceType type_of(const Sentence& sentence);
const std::string& talker_of(const Sentence& sentence);

// A heading, whichever sentence it came from.
struct HeadingFix {
  SentenceType type = SentenceType::kHdt;
  std::string talker;
  double heading_deg_true = 0.0;  // [0, 360); magnetic if magnetic_only
  bool magnetic_only = false;
  bool declination_from_config = false;  // HDG without variation, HDM
};

// The heading carried by an HDT, HDG, HDM or THS sentence; nullopt for the others.
std::optional<HeadingFix> heading_of(const Sentence& sentence);

// ---- Parsing ----------------------------------------------------------------------------------

struct ParseOptions {
  bool require_checksum = false;
  // Magnetic declination at the operating area [deg], east positive, in [-180, 180]: used by HDM
  // and by HDG without a variation.
  std::optional<double> declination_deg_east;
};

// Throws std::invalid_argument naming the value, e.g. for a declination of 200.
void check(const ParseOptions& options);

enum class ParseErrorKind {
  kBadChecksum,      // the checksum does not match, or is not two hex digits
  kMissingChecksum,  // no checksum, and one is required
  kUnparsable,       // malformed: the text names the field
  kUnsupported,      // a sentence not handled here (proprietary, encapsulated, other types)
  kInvalid,          // the device says the data are not valid (status V, mode V or N, empty)
};
const char* to_string(ParseErrorKind kind);  // "bad_checksum", ...

struct ParseError {
  ParseErrorKind kind = ParseErrorKind::kUnparsable;
  std::string text;  // e.g. "HDG: field 1 'abc' is not a number"
};

struct ParseResult {
  std::variant<Sentence, ParseError> value;

  bool ok() const { return value.index() == 0; }
  const Sentence* sentence() const { return std::get_if<Sentence>(&value); }
  const ParseError* error() const { return std::get_if<ParseError>(&value); }
};

// The XOR of the characters between the leading '$' or '!' and the '*' (or the end).
std::uint8_t nmea_checksum(std::string_view line);

// One line, without its terminator. A checksum "*hh" (hex digits in either case) is checked if
// present. Fields are numbered from 1 after the address ("HDG: field 1 ..."). Never throws for
// any line; throws std::invalid_argument if `options` fail check().
ParseResult parse(std::string_view line, const ParseOptions& options = {});

// ---- Decoder ----------------------------------------------------------------------------------

// Every line is counted in exactly one of the eight counters.
struct NmeaCounters {
  std::uint64_t ok = 0;
  std::uint64_t bad_checksum = 0;
  std::uint64_t missing_checksum = 0;
  std::uint64_t unparsable = 0;
  std::uint64_t unsupported = 0;  // not an error: sentences for other listeners
  std::uint64_t invalid = 0;
  std::uint64_t overlong = 0;
  std::uint64_t garbage = 0;
  std::string last_error;  // the last problem (not unsupported), quoting the line

  std::uint64_t total() const {
    return ok + bad_checksum + missing_checksum + unparsable + unsupported + invalid + overlong +
           garbage;
  }
};

// A LineFramer and parse() with fixed options, counting what it sees.
class NmeaDecoder {
 public:
  // Throws std::invalid_argument for options failing check() or max_line_chars == 0.
  explicit NmeaDecoder(ParseOptions options = {}, std::size_t max_line_chars = 120);

  // The sentences decoded from `bytes`, in order. Never throws for any input.
  std::vector<Sentence> feed(std::string_view bytes);

  const NmeaCounters& counters() const { return counters_; }
  const ParseOptions& options() const { return options_; }

 private:
  ParseOptions options_;
  LineFramer framer_;
  NmeaCounters counters_;
};

}  // namespace helmtune::field
