// A stored record as a reader knows it: its event, year, magnitude and station, then the file
// ("Northridge-01 1994 M6.7, Sylmar (RSN1084_NORTHR_SCS052.AT2)"); the file's name alone when
// nothing is known of it (a synthesised record).
#pragma once

#include <string>

#include "store/store.h"

namespace vida::report {

std::string RecordLabel(const store::RecordRow& r);

}  // namespace vida::report
