#include "tsattitude/calib/report.h"

namespace tsattitude::calib {

std::string renderReport(const ReportInput&) { return "<!DOCTYPE html><html><body>report</body></html>\n"; }

}  // namespace tsattitude::calib
