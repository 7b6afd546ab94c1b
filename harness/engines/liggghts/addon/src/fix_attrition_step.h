/* attrition-kit LIGGGHTS add-on: fix attrition/step, the per-particle accounting of
   tangential history/attrition once per step.

   Copyright (C) the attrition-kit authors.
   This program is free software; you can redistribute it and/or modify it
   under the terms of the GNU General Public License as published by the Free
   Software Foundation; either version 2 of the License, or (at your option)
   any later version. See harness/engines/liggghts/addon/COPYING.

   Usage: fix ID all attrition/step   (after pair_style gran and the fix wall/gran)

   In LIGGGHTS the pair pass (pair->compute) and each wall pass (fix wall/gran,
   post_force) run separately, so the contacts only add this step's requests to
   per-atom buffers. At END_OF_STEP (after final_integrate; the reference's
   accounting is equivalent there, nothing in the step's mechanics reads it) this
   fix grants them per local atom like refmodel/accounting.py WearState.apply and
   refmodel/wear.py clamp (docs/model.md R6, R8, R10-R12, R15):
   - moisture gate (coatingAttrition): maxMoisture > 0 and surfaceLiquidContent >=
     maxMoisture grants nothing;
   - cap = min(1, attritionLimit [x coating0 under coatingAttrition], coating0);
     a request sum beyond the room left is scaled (erosive and abrasive alike) so
     that the total lands exactly on the cap;
   - attrition, attritionFlux = granted / dt, attrition_erosive / _abrasive,
     coating = coating0 - attrition, frictionalHeatingPower, frictionalHeat;
   - coatingSpeciesName (R13): cap also species_mass0 / m0, species_mass =
     species_mass0 - attrition m0; changeParticleMass / changeParticleSize (R14):
     rmass = m0 (1 - attrition), radius = r0 (1 - attrition)^(1/3), density kept;
   - the request buffers are zeroed;
   - the running totals (attrition, its parts, frictionalHeat) are compensated
     (Kahan) sums with their compensation in *_carry, as refmodel/accounting.py
     kahan_add: a plain sum drifts by a rounding a step (1e-11 after 1e6 steps). */

#ifndef ATTRITION_KIT_FIX_ATTRITION_STEP_H
#define ATTRITION_KIT_FIX_ATTRITION_STEP_H

#include "fix.h"
#include "atom.h"
#include "atom_vec.h"
#include "update.h"
#include "modify.h"
#include "error.h"
#include "comm.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "attrition_model.h"
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixAttritionStep : public Fix {
 public:
  FixAttritionStep(LAMMPS * lmp, int narg, char ** arg) :
    Fix(lmp, narg, arg),
    attrition(NULL), flux(NULL), erosive(NULL), abrasive(NULL),
    attrition_c(NULL), erosive_c(NULL), abrasive_c(NULL), heat_c(NULL),
    req_e(NULL), req_a(NULL), req_p(NULL),
    coating(NULL), coating0(NULL), liquid(NULL), power(NULL), heat(NULL),
    species(NULL), species0(NULL), mass0(NULL), radius0(NULL), restored(false)
  {
    if (narg != 3) error->all(FLERR, "Illegal fix attrition/step command: fix ID group attrition/step");
    restart_global = 1;   // the accounting settings, checked against the next run's (restart)
    LIGGGHTS::ContactModels::AttritionDetail::shared().step_fixes++;
  }

  ~FixAttritionStep()
  {
    LIGGGHTS::ContactModels::AttritionDetail::shared().step_fixes--;
  }

  int setmask() { return FixConst::END_OF_STEP; }

  void init()
  {
    const LIGGGHTS::ContactModels::AttritionDetail::Shared & sh =
        LIGGGHTS::ContactModels::AttritionDetail::shared();
    if (!sh.configured)
      error->all(FLERR, "fix attrition/step needs tangential history/attrition (pair_style gran "
                 "or fix wall/gran) before it");
    if (restored && saved != sh.acc) {
      const std::string msg = "fix attrition/step: the restart file was written with other "
          "accounting settings; its per-particle state holds only for those: differs in" +
          LIGGGHTS::ContactModels::AttritionDetail::differing(saved, sh.acc);
      error->all(FLERR, msg.c_str());
    }
    attrition = per_atom("attrition");
    flux = per_atom("attritionFlux");
    req_e = per_atom("attrition_request_erosive");
    req_a = per_atom("attrition_request_abrasive");
    erosive = sh.acc.outputSeparate ? per_atom("attrition_erosive") : NULL;
    abrasive = sh.acc.outputSeparate ? per_atom("attrition_abrasive") : NULL;
    attrition_c = per_atom("attrition_carry");
    erosive_c = sh.acc.outputSeparate ? per_atom("attrition_erosive_carry") : NULL;
    abrasive_c = sh.acc.outputSeparate ? per_atom("attrition_abrasive_carry") : NULL;
    heat_c = sh.acc.heating ? per_atom("frictionalHeat_carry") : NULL;
    coating = sh.acc.coatingAttrition ? per_atom("coating") : NULL;
    coating0 = sh.acc.coatingAttrition ? per_atom("coating0") : NULL;
    liquid = sh.acc.coatingAttrition ? per_atom("surfaceLiquidContent") : NULL;
    req_p = sh.acc.heating ? per_atom("attrition_request_power") : NULL;
    power = sh.acc.heating ? per_atom("frictionalHeatingPower") : NULL;
    heat = sh.acc.heating ? per_atom("frictionalHeat") : NULL;
    species = sh.acc.species ? per_atom("species_mass") : NULL;
    species0 = sh.acc.species ? per_atom("species_mass0") : NULL;
    mass0 = (sh.acc.species || sh.acc.changeMass) ? per_atom("attrition_mass0") : NULL;
    radius0 = sh.acc.changeSize ? per_atom("attrition_radius0") : NULL;
    // R14 changes radius / rmass of local atoms; the next pair pass reads them of ghost
    // atoms too, which forward communication (x, v, omega) does not refresh between
    // reneighbourings: rad_mass_vary_flag (as fix adapt) makes atom_style sphere send
    // radius, rmass and density with it. atom->init() ran before the fixes' init():
    // redo the atom style's, so that comm->init() (after this) sizes the messages.
    // (LIGGGHTS 3.8 unpacks them only with ghost velocities, which pair gran requires.)
    const int vary = (sh.acc.changeMass || sh.acc.changeSize) ? 1 : 0;
    if (vary != rad_mass_vary_flag) {
      rad_mass_vary_flag = vary;
      atom->avec->init();
    }
    const int ntypes = atom->ntypes;
    limit.assign(ntypes + 1, 1.0);
    moisture.assign(ntypes + 1, 0.0);
    if (sh.acc.useAttritionLimit) per_type("attritionLimit", limit);
    if (sh.acc.coatingAttrition) per_type("maxMoisture", moisture);
  }

  // restart files: the per-particle state is in the fix property/atom instances
  // (restart yes); this fix keeps the settings that state was accumulated under
  void write_restart(FILE * fp)
  {
    if (comm->me != 0) return;
    const LIGGGHTS::ContactModels::AttritionDetail::Accounting & a =
        LIGGGHTS::ContactModels::AttritionDetail::shared().acc;
    const double list[NSAVED] = {on(a.useAttritionLimit), on(a.coatingAttrition),
                                 on(a.outputSeparate), on(a.heating), on(a.species),
                                 on(a.changeMass), on(a.changeSize)};
    const int size = NSAVED * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), NSAVED, fp);
  }

  void restart(char * buf)
  {
    const double * const list = reinterpret_cast<double *>(buf);
    saved.useAttritionLimit = list[0] != 0.0;
    saved.coatingAttrition = list[1] != 0.0;
    saved.outputSeparate = list[2] != 0.0;
    saved.heating = list[3] != 0.0;
    saved.species = list[4] != 0.0;
    saved.changeMass = list[5] != 0.0;
    saved.changeSize = list[6] != 0.0;
    restored = true;
  }

  void end_of_step()
  {
    const LIGGGHTS::ContactModels::AttritionDetail::Shared & sh =
        LIGGGHTS::ContactModels::AttritionDetail::shared();
    const int nlocal = atom->nlocal;
    const int * const type = atom->type;
    const double dt = update->dt;
    double * const att = attrition->vector_atom;
    double * const fl = flux->vector_atom;
    double * const re = req_e->vector_atom;
    double * const ra = req_a->vector_atom;
    for (int i = 0; i < nlocal; i++) {
      double e = re[i];
      double a = ra[i];
      re[i] = ra[i] = 0.0;
      double cap = 1.0;   // no particle loses more than its whole volume
      if (sh.acc.coatingAttrition) {
        double & c0 = coating0->vector_atom[i];
        if (c0 < 0.0) c0 = coating->vector_atom[i] + att[i];   // first step of this atom
        const double mm = moisture[type[i]];
        if (mm > 0.0 && liquid->vector_atom[i] >= mm) e = a = 0.0;   // R12, strict
        if (sh.acc.useAttritionLimit) cap = std::min(cap, limit[type[i]] * c0);   // R11
        cap = std::min(cap, c0);   // R10
      } else if (sh.acc.useAttritionLimit) {
        cap = std::min(cap, limit[type[i]]);   // R6
      }
      // initial mass and radius: taken at this atom's first step (nothing changed them yet)
      if (mass0 && mass0->vector_atom[i] < 0.0) mass0->vector_atom[i] = atom->rmass[i];
      if (radius0 && radius0->vector_atom[i] < 0.0) radius0->vector_atom[i] = atom->radius[i];
      if (sh.acc.species) {   // R13
        double & s0 = species0->vector_atom[i];
        if (s0 < 0.0) s0 = species->vector_atom[i] + att[i] * mass0->vector_atom[i];
        cap = std::min(cap, s0 / mass0->vector_atom[i]);
      }
      // refmodel/wear.py clamp
      const double done = att[i];
      const double total = e + a;
      const double room = std::max(cap - done, 0.0);
      if (total > room) {
        const double scale = room / total;
        e *= scale;
        a *= scale;
        att[i] = std::max(cap, done);   // exactly on the cap, nothing left to carry
        attrition_c->vector_atom[i] = 0.0;
      } else {
        kahan_add(att[i], attrition_c->vector_atom[i], e + a);
      }
      if (erosive) kahan_add(erosive->vector_atom[i], erosive_c->vector_atom[i], e);
      if (abrasive) kahan_add(abrasive->vector_atom[i], abrasive_c->vector_atom[i], a);
      fl[i] = (e + a) / dt;   // R8
      if (sh.acc.coatingAttrition)
        coating->vector_atom[i] = std::max(coating0->vector_atom[i] - att[i], 0.0);
      if (sh.acc.species)
        species->vector_atom[i] =
            std::max(species0->vector_atom[i] - att[i] * mass0->vector_atom[i], 0.0);
      // R14: at the end of the step, after the second half kick
      if (sh.acc.changeSize) atom->radius[i] = radius0->vector_atom[i] * cbrt(1.0 - att[i]);
      if (sh.acc.changeMass) atom->rmass[i] = mass0->vector_atom[i] * (1.0 - att[i]);
      if (sh.acc.heating) {   // R15
        const double p = req_p->vector_atom[i];
        req_p->vector_atom[i] = 0.0;
        power->vector_atom[i] = p;
        kahan_add(heat->vector_atom[i], heat_c->vector_atom[i], p * dt);
      }
    }
  }

 private:
  FixPropertyAtom * attrition, * flux, * erosive, * abrasive;
  FixPropertyAtom * attrition_c, * erosive_c, * abrasive_c, * heat_c;   // Kahan compensations
  FixPropertyAtom * req_e, * req_a, * req_p;
  FixPropertyAtom * coating, * coating0, * liquid, * power, * heat;
  FixPropertyAtom * species, * species0, * mass0, * radius0;
  std::vector<double> limit;      // per type, index 1..ntypes
  std::vector<double> moisture;
  static const int NSAVED = 7;
  static double on(bool b) { return b ? 1.0 : 0.0; }
  LIGGGHTS::ContactModels::AttritionDetail::Accounting saved;   // from a restart file
  bool restored;

  // total += increment with Kahan's compensation carry (the lost low part, negated);
  // (exact as long as the build does not use -ffast-math, which would undo it)
  static void kahan_add(double & total, double & carry, double increment)
  {
    const double y = increment - carry;
    const double t = total + y;
    carry = (t - total) - y;
    total = t;
  }

  FixPropertyAtom * per_atom(const char * name)
  {
    return static_cast<FixPropertyAtom*>(
        modify->find_fix_property(name, "property/atom", "scalar", 0, 0, style));
  }

  void per_type(const char * name, std::vector<double> & out)
  {
    const int ntypes = atom->ntypes;
    FixPropertyGlobal * g = static_cast<FixPropertyGlobal*>(
        modify->find_fix_property(name, "property/global", "peratomtype", ntypes, 0, style));
    for (int t = 1; t <= ntypes; t++) out[t] = g->compute_vector(t - 1);
  }
};

}

#endif
