#include "report/record_label.h"

#include <cstdio>

namespace vida::report {

std::string RecordLabel(const store::RecordRow& r) {
  std::string l;
  if (r.event) l = *r.event;
  if (r.event_year) l += (l.empty() ? "" : " ") + std::to_string(*r.event_year);
  if (r.magnitude) {
    char m[16];
    std::snprintf(m, sizeof m, "M%.1f", *r.magnitude);
    l += (l.empty() ? "" : " ") + std::string(m);
  }
  if (r.station) l += (l.empty() ? "" : ", ") + *r.station;
  return l.empty() ? r.name : l + " (" + r.name + ")";
}

}  // namespace vida::report
