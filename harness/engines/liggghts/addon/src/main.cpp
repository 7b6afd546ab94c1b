/* liggghts-attrition: Debian's LIGGGHTS-PUBLIC 3.8 plus the tangential model
   "history/attrition" (attrition_model.h) and the fix style "attrition/step"
   (fix_attrition_step.h), registered at run time.

   Copyright (C) the attrition-kit authors.
   This program is free software; you can redistribute it and/or modify it
   under the terms of the GNU General Public License as published by the Free
   Software Foundation; either version 2 of the License, or (at your option)
   any later version. See harness/engines/liggghts/addon/COPYING. */

#include <mpi.h>
#include "lammps.h"
#include "input.h"
#include "error.h"

#include "contact_models.h"
#include "granular_pair_style.h"
#include "granular_wall.h"
#include "pair_gran_base.h"
#include "fix_wall_gran_base.h"
#include "attrition_model.h"
#include "modify.h"
#include "fix_attrition_step.h"
#include <map>
#include <string>

using namespace LAMMPS_NS;
using namespace LIGGGHTS;
using namespace LIGGGHTS::ContactModels;

// Fix styles: LIGGGHTS 3.8 has no run-time registration for them; Modify keeps its
// style table in the private member `fix_map` (modify.h), filled in Modify's
// constructor from the compiled-in style_fix.h; private_access.h reaches it. The
// member's type is spelled out because Modify::FixCreator is private too.
typedef Fix * (*AddonFixCreator)(LAMMPS *, int, char **);
struct FixTable { typedef std::map<std::string, AddonFixCreator> * Modify::*type; };
template struct PrivateAccess<FixTable, &Modify::fix_map>;

namespace {

template<typename T>
PairStyles::IGranularPairStyle * create_pair(LAMMPS * lmp, PairGran * parent, const int64_t hash)
{ return new T(lmp, parent, hash); }

template<typename T>
Walls::IGranularWall * create_wall(LAMMPS * lmp, FixWallGran * parent, const int64_t hash)
{ return new T(lmp, parent, hash); }

template<int NORMAL>
void register_combination()
{
  typedef GranStyle<NORMAL, TANGENTIAL_HISTORY_ATTRITION, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT> Style;
  typedef ContactModel<Style> CModel;
  PairStyles::Factory::instance().addStyle("gran", Style::HASHCODE, &create_pair<PairStyles::Granular<CModel> >);
  Walls::Factory::instance().addStyle("gran", Style::HASHCODE, &create_wall<Walls::Granular<CModel> >);
}

void register_history_attrition()
{
  ContactModels::Factory::instance().addTangentialModel("history/attrition", TANGENTIAL_HISTORY_ATTRITION);
  register_combination<HERTZ>();
  register_combination<HOOKE>();
}

Fix * create_fix_attrition_step(LAMMPS * lmp, int narg, char ** arg)
{ return new FixAttritionStep(lmp, narg, arg); }

void register_fix_styles(LAMMPS * lmp)
{
  const FixTable::type member = PrivateMember<FixTable>::pointer();
  if (!member || !(lmp->modify->*member))
    lmp->error->all(FLERR, "liggghts-attrition: cannot reach Modify::fix_map to register attrition/step");
  std::map<std::string, AddonFixCreator> * const map = lmp->modify->*member;
  (*map)["attrition/step"] = &create_fix_attrition_step;
}

}

int main(int argc, char ** argv)
{
  MPI_Init(&argc, &argv);
  register_history_attrition();
  LAMMPS * lmp = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  register_fix_styles(lmp);   // after Modify's constructor filled its table
  lmp->input->file();
  delete lmp;
  MPI_Finalize();
  return 0;
}
