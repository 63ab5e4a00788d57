#include "tsattitude/formats/observations.h"

#include <cmath>
#include <set>

#include "tsattitude/base/file.h"
#include "tsattitude/base/parse.h"

namespace tsattitude::formats {

namespace {

constexpr const char* kColumns[] = {"step",  "alpha_deg", "beta_deg", "gamma_deg", "hz_rad", "v_rad",
                                    "dist_m", "u_px",     "v_px",     "eta_rad",   "mu_rad"};
constexpr size_t kStandardColumns = sizeof(kColumns) / sizeof(kColumns[0]);

std::string where(const std::string& source, int line) { return source + ":" + std::to_string(line) + ": "; }

std::string columnName(size_t index, const std::vector<std::string>& header) {
  return "column " + std::to_string(index + 1) + " (" + (index < header.size() ? header[index] : "?") + ")";
}

}  // namespace

const char* toString(Step step) {
  switch (step) {
    case Step::kReference: return "reference";
    case Step::kImaging: return "imaging";
    case Step::kInclinometer: return "inclinometer";
    case Step::kVerification: return "verification";
  }
  return "?";
}

Result<Observations> parseObservations(const std::string& text, const std::string& source) {
  Observations out;
  out.source = source;
  std::vector<std::string> header;
  int line_number = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    if (line.front() == '#') {
      out.comments.emplace_back(trim(line.substr(1)));
      continue;
    }
    auto fields = splitFields(line, ',');
    if (header.empty()) {
      std::set<std::string> seen;
      for (auto f : fields) {
        std::string name(trim(f));
        if (name.empty()) return makeError(where(source, line_number) + "header has an empty column name");
        if (!seen.insert(name).second) {
          return makeError(where(source, line_number) + "header names column '" + name + "' twice");
        }
        header.push_back(name);
      }
      for (size_t i = 0; i < kStandardColumns; ++i) {
        if (i >= header.size() || header[i] != kColumns[i]) {
          bool present = seen.count(kColumns[i]) > 0;
          return makeError(where(source, line_number) + "header column " + std::to_string(i + 1) + " must be '" +
                           kColumns[i] + "'" + (present ? " (it is elsewhere: the order is fixed)" : " (missing)") +
                           "; expected the header " + kObservationHeader);
        }
      }
      out.extra_columns.assign(header.begin() + kStandardColumns, header.end());
      continue;
    }
    if (fields.size() != header.size()) {
      return makeError(where(source, line_number) + "has " + std::to_string(fields.size()) + " fields, the header " +
                       std::to_string(header.size()));
    }
    ObservationRow row;
    row.row = static_cast<int>(out.rows.size()) + 1;
    row.line = line_number;
    std::string_view step = trim(fields[0]);
    if (step == "reference") {
      row.step = Step::kReference;
    } else if (step == "imaging") {
      row.step = Step::kImaging;
    } else if (step == "inclinometer") {
      row.step = Step::kInclinometer;
    } else if (step == "verification") {
      row.step = Step::kVerification;
    } else {
      return makeError(where(source, line_number) + columnName(0, header) + ": unknown step '" + std::string(step) +
                       "' (expected reference, imaging, inclinometer or verification)");
    }
    double* targets[] = {&row.alpha_deg, &row.beta_deg, &row.gamma_deg, &row.hz_rad, &row.v_rad, &row.dist_m,
                         &row.u_px,      &row.v_px,     &row.eta_rad,   &row.mu_rad};
    const bool u_empty = trim(fields[7]).empty(), v_empty = trim(fields[8]).empty();
    if (u_empty != v_empty) {
      return makeError(where(source, line_number) + columnName(u_empty ? 7 : 8, header) +
                       ": empty while the other spot coordinate is not (both empty means no spot)");
    }
    row.has_spot = !u_empty;
    for (size_t i = 1; i < kStandardColumns; ++i) {
      if (!row.has_spot && (i == 7 || i == 8)) continue;
      std::string_view field = trim(fields[i]);
      auto value = parseDouble(field);
      if (!value || !std::isfinite(*value)) {
        return makeError(where(source, line_number) + columnName(i, header) + ": expected a finite number, got '" +
                         std::string(field) + "'");
      }
      *targets[i - 1] = *value;
    }
    for (size_t i = kStandardColumns; i < fields.size(); ++i) row.extra.emplace_back(trim(fields[i]));
    out.rows.push_back(std::move(row));
  }
  if (header.empty()) return makeError(source + ": no header line (expected " + kObservationHeader + ")");
  return out;
}

Result<Observations> readObservations(const std::string& path) {
  auto text = readFile(path);
  if (!text) return text.error();
  return parseObservations(*text, path);
}

model::FusionInput fusionInput(const ObservationRow& row) {
  model::FusionInput in;
  in.u_px = row.has_spot ? row.u_px : std::nan("");
  in.v_px = row.has_spot ? row.v_px : std::nan("");
  in.eta_rad = row.eta_rad;
  in.mu_rad = row.mu_rad;
  in.hz_rad = row.hz_rad;
  in.v_rad = row.v_rad;
  return in;
}

std::string formatObservationRow(const ObservationRow& r) {
  std::string s = toString(r.step);
  for (double v : {r.alpha_deg, r.beta_deg, r.gamma_deg, r.hz_rad, r.v_rad, r.dist_m}) s += "," + formatDouble(v);
  if (r.has_spot) {
    s += "," + formatDouble(r.u_px) + "," + formatDouble(r.v_px);
  } else {
    s += ",,";
  }
  s += "," + formatDouble(r.eta_rad) + "," + formatDouble(r.mu_rad);
  for (const auto& e : r.extra) s += "," + e;
  return s;
}

}  // namespace tsattitude::formats
