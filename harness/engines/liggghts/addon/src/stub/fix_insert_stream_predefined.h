// SPDX-License-Identifier: GPL-2.0-or-later (see COPYING in harness/engines/liggghts/addon)
// Stub replacing Debian's broken /usr/include/liggghts/fix_insert_stream_predefined.h
// (it derives from the undeclared FixInsertStream). pair_gran_base.h only needs
// has_inserted() and copy_history(); the add-on never creates this fix, and the
// loop in pair_gran_base.h runs over zero instances unless a script uses
// fix insert/stream/predefined (then the library's real class is behind the pointer,
// and these inline stubs would be wrong: not supported by the add-on).
#ifndef LMP_FIX_INSERT_STREAM_PREDEFINED_STUB_H
#define LMP_FIX_INSERT_STREAM_PREDEFINED_STUB_H
#include "fix.h"
namespace LAMMPS_NS {
class FixInsertStreamPredefined : public Fix {
 public:
  bool has_inserted() const { return false; }
  void copy_history(const int, const int, double * const) const {}
};
}
#endif
