/* liggghts-attrition: Debian's LIGGGHTS-PUBLIC 3.8 plus the tangential model
   "history/attrition" (attrition_model.h), registered at run time.

   Copyright (C) the attrition-kit authors.
   This program is free software; you can redistribute it and/or modify it
   under the terms of the GNU General Public License as published by the Free
   Software Foundation; either version 2 of the License, or (at your option)
   any later version. See harness/liggghts_addon/COPYING. */

#include <mpi.h>
#include "lammps.h"
#include "input.h"

#include "contact_models.h"
#include "granular_pair_style.h"
#include "granular_wall.h"
#include "pair_gran_base.h"
#include "fix_wall_gran_base.h"
#include "attrition_model.h"

using namespace LAMMPS_NS;
using namespace LIGGGHTS;
using namespace LIGGGHTS::ContactModels;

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

}

int main(int argc, char ** argv)
{
  MPI_Init(&argc, &argv);
  register_history_attrition();
  LAMMPS * lmp = new LAMMPS(argc, argv, MPI_COMM_WORLD);
  lmp->input->file();
  delete lmp;
  MPI_Finalize();
  return 0;
}
