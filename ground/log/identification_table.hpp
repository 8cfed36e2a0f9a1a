// The identification of one experiment as text tables: per parameter the paper's describing
// function, the corrected DF and the refined fit with its 95 % interval; the refined fit's
// quality; the gains designed from each method. Takes only common/ types, so that any
// program that has an IdentificationReport (helmtune-log identify, a proposal display) can
// print the same tables.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "helmtune/design.hpp"
#include "helmtune/prediction.hpp"
#include "helmtune/refined_identification.hpp"

namespace helmtune {

enum class IdentificationMethod { kPaper, kCorrected, kRefined };

// "DF (paper)", "DF corrected", "refined".
std::string_view method_label(IdentificationMethod m);
// "df", "corrected", "refined" or "all" (all three, in that order); nullopt otherwise.
std::optional<std::vector<IdentificationMethod>> parse_methods(std::string_view text);

// The model a method gave, or its error.
Result<YawModel> method_model(const IdentificationReport& report, IdentificationMethod m);

struct MethodGains {
  IdentificationMethod method = IdentificationMethod::kPaper;
  Result<HeadingGains> gains = Error{"not designed"};
};

// Gains from each method's model. Without `loop`: design_gains(), eqs. (8)-(10), (12) (the
// paper's with its identified parameters). With it: design_for_loop() for the KF, as the
// agent proposes them, falling back to the paper's design when no gains meet G_m there.
std::vector<MethodGains> design_from(const IdentificationReport& report,
                                     const std::vector<IdentificationMethod>& methods,
                                     const DesignOptions& design,
                                     const std::optional<LoopSetup>& loop = std::nullopt);

// The tables for `methods` (the refined fit's quality only when it is among them); `gains`
// as design_from() gives them, designed with `design` (and `loop`, if it was given).
std::string format_identification(const IdentificationReport& report,
                                  const std::vector<IdentificationMethod>& methods,
                                  const std::vector<MethodGains>& gains,
                                  const DesignOptions& design,
                                  const std::optional<LoopSetup>& loop = std::nullopt);

}  // namespace helmtune
