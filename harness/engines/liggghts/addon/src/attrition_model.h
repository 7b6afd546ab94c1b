/* attrition-kit LIGGGHTS add-on: tangential model "history/attrition".

   Copyright (C) the attrition-kit authors.
   This program is free software; you can redistribute it and/or modify it
   under the terms of the GNU General Public License as published by the Free
   Software Foundation; either version 2 of the License, or (at your option)
   any later version. See harness/engines/liggghts/addon/COPYING.

   Mechanics: TangentialModel<TANGENTIAL_HISTORY> of LIGGGHTS 3.8, unchanged
   (this class derives from it and calls it first). Wear on top, following
   docs/model.md R1-R3, R8, R9:
   - erosion alpha_e u^2 rho_p d_p once per contact, at its first step in
     contact (u = |vn|), each particle with its own density and diameter;
   - abrasion alpha_a |Fn| |vtr| dt every step in contact;
   - nothing in the set-up evaluation (shearupdate == 0);
   - useVelocityLimit (erode only if u > u_0, R4) and useForceLimit (no abrasion
     while |Fn| < Fn_min, R5);
   - heating_tangential_history: half of the base's P_diss to each particle (R15).
   This model only REQUESTS: each contact adds its wear to the per-atom buffers
   attrition_request_erosive / _abrasive (and the power to attrition_request_power);
   fix attrition/step (fix_attrition_step.h) grants them once per step after the pair
   pass and every wall pass: cap/clamp (R6, R11), coating and moisture gate (R10-R12),
   attrition, attritionFlux (R8), attrition_erosive/_abrasive, heating outputs,
   species (R13), mass and size change (R14).
   Missing: settings validation (R17); see README.md. */

#ifndef ATTRITION_KIT_TANGENTIAL_MODEL_HISTORY_ATTRITION_H
#define ATTRITION_KIT_TANGENTIAL_MODEL_HISTORY_ATTRITION_H

#include "contact_models.h"
#include "private_access.h"
#include "tangential_model_history.h"
#include "global_properties.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "modify.h"
#include "update.h"
#include "atom.h"
#include "error.h"
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

// Settings keeps its keyword table private (see private_access.h)
struct SettingsTable { typedef std::map<std::string, Setting*> Settings::*type; };
template struct PrivateAccess<SettingsTable, &Settings::settings>;

namespace LIGGGHTS {
namespace ContactModels {

// Unused by LIGGGHTS 3.8 (ids in use: no_history 1, history 2, tan_luding 4).
static const int TANGENTIAL_HISTORY_ATTRITION = 40;

namespace AttritionDetail {
// Settings shared by every history/attrition model of the run (pair_style and all
// fix wall/gran) and read by fix attrition/step (fix_attrition_step.h), which does
// the per-particle accounting once per step after all passes.
// The settings that decide the per-particle accounting of a step. Every
// history/attrition model (pair_style gran and each fix wall/gran) must agree on them:
// fix attrition/step does that accounting once for all of them.
struct Accounting {
  bool useAttritionLimit;
  bool coatingAttrition;
  bool outputSeparate;
  bool heating;             // heating_tangential_history of the base
  bool species;             // coatingSpeciesName given
  bool changeMass;
  bool changeSize;
  Accounting() : useAttritionLimit(false), coatingAttrition(false), outputSeparate(false),
                 heating(false), species(false), changeMass(false), changeSize(false) {}
  bool operator!=(const Accounting & o) const {
    return useAttritionLimit != o.useAttritionLimit || coatingAttrition != o.coatingAttrition ||
           outputSeparate != o.outputSeparate || heating != o.heating || species != o.species ||
           changeMass != o.changeMass || changeSize != o.changeSize;
  }
};

// the names of the settings in which a and b differ, each after a space
inline std::string differing(const Accounting & a, const Accounting & b)
{
  std::string out;
  if (a.useAttritionLimit != b.useAttritionLimit) out += " useAttritionLimit";
  if (a.coatingAttrition != b.coatingAttrition) out += " coatingAttrition";
  if (a.outputSeparate != b.outputSeparate) out += " outputAttritionSeparate";
  if (a.heating != b.heating) out += " heating_tangential_history";
  if (a.species != b.species) out += " coatingSpeciesName";
  if (a.changeMass != b.changeMass) out += " changeParticleMass";
  if (a.changeSize != b.changeSize) out += " changeParticleSize";
  return out;
}

struct Shared {
  bool configured;          // a history/attrition model has parsed its settings
  Accounting acc;
  int step_fixes;           // live fix attrition/step instances
  Shared() : configured(false), step_fixes(0) {}
};

// A string-valued setting (coatingSpeciesName NAME). LIGGGHTS 3.8's Settings has
// only on/off, yes/no and double settings and keeps its table private; the table is
// reached like Modify::fix_map in main.cpp: through an explicit template
// instantiation, which may name a private member ([temp.explicit]).
class StringSetting : public Setting {
 public:
  explicit StringSetting(const std::string & n) : Setting(n, 1) {}
  virtual ~StringSetting() {}
  void addTarget(std::string * t) { targets.push_back(t); }
  int parseArguments(char ** args) {
    if (name != args[0]) return 0;
    for (size_t k = 0; k < targets.size(); k++) *targets[k] = args[1];
    return 2;
  }
  void print_value(FILE * out) { fprintf(out, "%s", targets.empty() ? "" : targets[0]->c_str()); }
 private:
  std::vector<std::string*> targets;
};


inline void registerString(Settings & settings, const char * name, std::string & target)
{
  std::map<std::string, Setting*> & table =
      settings.*PrivateMember<SettingsTable>::pointer();
  if (table.find(name) == table.end()) table[name] = new StringSetting(name);  // Settings deletes it
  StringSetting * st = dynamic_cast<StringSetting*>(table[name]);
  if (st) st->addTarget(&target);
}
inline Shared & shared() { static Shared s; return s; }

inline MatrixProperty * createAbrasive(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "abrasiveWearSeverity", caller, sc, 0.0, BIG); }
inline MatrixProperty * createErosive(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "erosiveWearSeverity", caller, sc, 0.0, BIG); }
inline MatrixProperty * createVelocityLimit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "velocityLimit", caller, sc, 0.0, BIG); }
inline MatrixProperty * createForceLimit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypePairProperty(r, "forceLimit", caller, sc, 0.0, BIG); }
inline VectorProperty * createAttritionLimit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypeProperty(r, "attritionLimit", caller, sc, 0.0, 1.0); }
inline VectorProperty * createMaxMoisture(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createPerTypeProperty(r, "maxMoisture", caller, sc, 0.0, BIG); }
inline ScalarProperty * createCoatingInit(PropertyRegistry & r, const char * caller, bool sc)
{ return MODEL_PARAMS::createScalarProperty(r, "coatingInit", caller, sc, 0.0, 1.0); }

// A scalar fix property/atom NAME (fix ID = variable name = NAME), created unless
// it exists (a script may define it first, e.g. coating with `set` values).
inline FixPropertyAtom * per_atom(Modify * modify, const char * name, const char * init,
                                  bool restart = true)
{
  const char * caller = "tangential_model history/attrition";
  FixPropertyAtom * fix = static_cast<FixPropertyAtom*>(
      modify->find_fix_property(name, "property/atom", "scalar", 0, 0, caller, false));
  if (fix) return fix;
  char * fixarg[9];
  fixarg[0] = (char*)name;             // fix ID: dump custom ... f_NAME
  fixarg[1] = (char*)"all";
  fixarg[2] = (char*)"property/atom";
  fixarg[3] = (char*)name;             // variable name
  fixarg[4] = (char*)"scalar";
  fixarg[5] = (char*)(restart ? "yes" : "no");  // restart
  fixarg[6] = (char*)"no";             // communicate ghost: only local atoms are used
  fixarg[7] = (char*)"no";             // reverse communication
  fixarg[8] = (char*)init;
  return modify->add_fix_property_atom(9, static_cast<char**>(fixarg), caller);
}
}

template<>
class TangentialModel<TANGENTIAL_HISTORY_ATTRITION> : public TangentialModel<TANGENTIAL_HISTORY>
{
  typedef TangentialModel<TANGENTIAL_HISTORY> Base;

  double ** abrasiveSeverity;
  double ** erosiveSeverity;
  double ** velocityLimit;
  double ** forceLimit;
  double * attritionLimit;   // connected for validation; fix attrition/step reads the values
  double * maxMoisture;
  double coatingInit;
  bool useVelocityLimit;
  bool useForceLimit;
  bool useAttritionLimit;
  bool coatingAttrition;
  bool outputSeparate;
  bool changeMass;
  bool changeSize;
  std::string speciesName;   // coatingSpeciesName; empty = off
  int touch_offset;          // history: (last step in contact) + 1, 0 = never
  // this step's requests, summed over all passes, granted by fix attrition/step
  FixPropertyAtom * fix_request_erosive;
  FixPropertyAtom * fix_request_abrasive;
  FixPropertyAtom * fix_request_power;  // heating_tangential_history only

  inline void add_request(const int k, const double xi_e, const double xi_a)
  {
    fix_request_erosive->vector_atom[k] += xi_e;
    fix_request_abrasive->vector_atom[k] += xi_a;
  }

public:
  TangentialModel(LAMMPS * lmp, IContactHistorySetup * hsetup, class ContactModelBase * c) :
    Base(lmp, hsetup, c),
    abrasiveSeverity(NULL), erosiveSeverity(NULL), velocityLimit(NULL), forceLimit(NULL),
    attritionLimit(NULL), maxMoisture(NULL), coatingInit(0.0),
    useVelocityLimit(false), useForceLimit(false), useAttritionLimit(false),
    coatingAttrition(false), outputSeparate(false), changeMass(false), changeSize(false),
    touch_offset(-1),
    fix_request_erosive(NULL), fix_request_abrasive(NULL), fix_request_power(NULL)
  {
    touch_offset = hsetup->add_history_value("attrition_last_touch", "0");
  }

  inline void registerSettings(Settings & settings)
  {
    Base::registerSettings(settings);
    settings.registerOnOff("useVelocityLimit", useVelocityLimit, false);
    settings.registerOnOff("useForceLimit", useForceLimit, false);
    settings.registerOnOff("useAttritionLimit", useAttritionLimit, false);
    settings.registerOnOff("coatingAttrition", coatingAttrition, false);
    settings.registerOnOff("outputAttritionSeparate", outputSeparate, false);
    settings.registerOnOff("changeParticleMass", changeMass, false);
    settings.registerOnOff("changeParticleSize", changeSize, false);
    AttritionDetail::registerString(settings, "coatingSpeciesName", speciesName);
  }

  inline void postSettings(IContactHistorySetup * hsetup, ContactModelBase * cmb)
  {
    Base::postSettings(hsetup, cmb);
    AttritionDetail::Accounting mine;
    mine.useAttritionLimit = useAttritionLimit;
    mine.coatingAttrition = coatingAttrition;
    mine.outputSeparate = outputSeparate;
    mine.heating = heating;
    mine.species = !speciesName.empty();
    mine.changeMass = changeMass;
    mine.changeSize = changeSize;
    AttritionDetail::Shared & sh = AttritionDetail::shared();
    if (sh.configured && sh.acc != mine) {
      const std::string msg = "tangential history/attrition: pair_style gran and every fix "
          "wall/gran must use the same useAttritionLimit, coatingAttrition, "
          "outputAttritionSeparate, heating_tangential_history, coatingSpeciesName, "
          "changeParticleMass and changeParticleSize (one per-particle accounting per step); "
          "this one differs in" + AttritionDetail::differing(sh.acc, mine);
      error->all(FLERR, msg.c_str());
    }
    if (!speciesName.empty() && coatingAttrition)
      error->all(FLERR, "tangential history/attrition: coatingSpeciesName and coatingAttrition "
                 "are alternatives; use one");
    // A wall's model would create the per-atom fixes below from inside fix wall/gran's
    // constructor, where Modify::add_fix is not re-entrant (it crashed); the pair style
    // creates them first. After read_restart the pair style exists but has parsed no
    // settings (a restart file keeps only its contact model's hash code).
    if (cmb->is_wall() && !sh.configured)
      error->all(FLERR, "tangential history/attrition: fix wall/gran needs pair_style gran ... "
                 "tangential history/attrition before it, with the same settings; after "
                 "read_restart too (a restart file keeps the pair style but not its settings)");
    sh.configured = true;
    sh.acc = mine;
    Modify * const m = modify;
    AttritionDetail::per_atom(m, "attrition", "0.0");
    AttritionDetail::per_atom(m, "attrition_carry", "0.0");   // Kahan compensations
    AttritionDetail::per_atom(m, "attritionFlux", "0.0");
    fix_request_erosive = AttritionDetail::per_atom(m, "attrition_request_erosive", "0.0", false);
    fix_request_abrasive = AttritionDetail::per_atom(m, "attrition_request_abrasive", "0.0", false);
    if (outputSeparate) {
      AttritionDetail::per_atom(m, "attrition_erosive", "0.0");
      AttritionDetail::per_atom(m, "attrition_abrasive", "0.0");
      AttritionDetail::per_atom(m, "attrition_erosive_carry", "0.0");
      AttritionDetail::per_atom(m, "attrition_abrasive_carry", "0.0");
    }
    if (coatingAttrition) {
      // initial coating: the script's own fix property/atom coating (per-particle values
      // by `set ... property/atom coating`), else coatingInit for every particle
      char init[64] = "0.0";
      FixPropertyGlobal * ci = static_cast<FixPropertyGlobal*>(m->find_fix_property(
          "coatingInit", "property/global", "scalar", 0, 0, "tangential_model history/attrition", false));
      if (ci) snprintf(init, sizeof(init), "%.17g", ci->compute_scalar());
      AttritionDetail::per_atom(m, "coating", init);
      AttritionDetail::per_atom(m, "surfaceLiquidContent", "0.0");
      AttritionDetail::per_atom(m, "coating0", "-1.0");   // -1: not yet taken (fix attrition/step)
    }
    if (!speciesName.empty()) {
      // kg of the species per particle (`set ... property/atom species_mass`); one species
      AttritionDetail::per_atom(m, "species_mass", "0.0");
      AttritionDetail::per_atom(m, "species_mass0", "-1.0");
    }
    if (!speciesName.empty() || changeMass)
      AttritionDetail::per_atom(m, "attrition_mass0", "-1.0");
    if (changeSize)
      AttritionDetail::per_atom(m, "attrition_radius0", "-1.0");
    if (heating) {
      fix_request_power = AttritionDetail::per_atom(m, "attrition_request_power", "0.0", false);
      AttritionDetail::per_atom(m, "frictionalHeatingPower", "0.0");
      AttritionDetail::per_atom(m, "frictionalHeat", "0.0");
      AttritionDetail::per_atom(m, "frictionalHeat_carry", "0.0");
    }
  }

  inline void connectToProperties(PropertyRegistry & registry)
  {
    // postSettings never ran: the pair style came from a restart file, which keeps only
    // the model's hash code; its settings and per-atom fixes would be missing
    if (!fix_request_erosive)
      error->all(FLERR, "tangential history/attrition: pair_style gran restored by read_restart "
                 "has no settings (a restart file keeps only the contact model); give "
                 "pair_style gran ... tangential history/attrition again after read_restart, "
                 "with the settings of the run that wrote the file");
    Base::connectToProperties(registry);
    const char * caller = "tangential_model history/attrition";
    registry.registerProperty("abrasiveWearSeverity", &AttritionDetail::createAbrasive);
    registry.registerProperty("erosiveWearSeverity", &AttritionDetail::createErosive);
    registry.connect("abrasiveWearSeverity", abrasiveSeverity, caller);
    registry.connect("erosiveWearSeverity", erosiveSeverity, caller);
    if (useVelocityLimit) {
      registry.registerProperty("velocityLimit", &AttritionDetail::createVelocityLimit);
      registry.connect("velocityLimit", velocityLimit, caller);
    }
    if (useForceLimit) {
      registry.registerProperty("forceLimit", &AttritionDetail::createForceLimit);
      registry.connect("forceLimit", forceLimit, caller);
    }
    if (useAttritionLimit) {
      registry.registerProperty("attritionLimit", &AttritionDetail::createAttritionLimit);
      registry.connect("attritionLimit", attritionLimit, caller);
    }
    if (coatingAttrition) {
      registry.registerProperty("maxMoisture", &AttritionDetail::createMaxMoisture);
      registry.connect("maxMoisture", maxMoisture, caller);
      registry.registerProperty("coatingInit", &AttritionDetail::createCoatingInit);
      registry.connect("coatingInit", coatingInit, caller);
    }
  }

  inline void surfacesIntersect(SurfacesIntersectData & sidata, ForceData & i_forces, ForceData & j_forces)
  {
    const double p_diss_before = sidata.P_diss;   // the normal model may add its own
    Base::surfacesIntersect(sidata, i_forces, j_forces);   // mechanics, unchanged

    if (!(sidata.computeflag && sidata.shearupdate)) return;   // R9: no wear in set-up
    if (AttritionDetail::shared().step_fixes == 0)
      error->one(FLERR, "tangential history/attrition needs `fix ID all attrition/step` "
                 "(it grants the per-particle wear requests once per step)");

    double * const touch = &sidata.contact_history[touch_offset];
    const double now = static_cast<double>(update->ntimestep);
    const bool new_contact = (*touch != now);   // stored value is (previous step) + 1
    *touch = now + 1.0;

    const int i = sidata.i;
    const int j = sidata.j;
    const int itype = sidata.itype;
    const int jtype = sidata.jtype;
    const double * const density = atom->density;
    const double * const radius = atom->radius;
    const int nlocal = atom->nlocal;
    // newton off: a pair with a ghost is computed on both ranks, each updates its own atom
    const bool do_j = !sidata.is_wall && j < nlocal;

    // R3: abrasion every step, Archard, same fraction for both particles
    double xi_a = 0.0;
    const double absFn = fabs(sidata.Fn);
    if (!useForceLimit || absFn >= forceLimit[itype][jtype]) {
      const double vtr = sqrt(sidata.vtr1*sidata.vtr1 + sidata.vtr2*sidata.vtr2 + sidata.vtr3*sidata.vtr3);
      xi_a = abrasiveSeverity[itype][jtype] * absFn * vtr * update->dt;
    }

    // R1, R2: erosion once per contact, each particle with its own rho_p and d_p
    double xi_ei = 0.0, xi_ej = 0.0;
    if (new_contact) {
      const double u = fabs(sidata.vn);
      if (!useVelocityLimit || u > velocityLimit[itype][jtype]) {
        const double a_e = erosiveSeverity[itype][jtype];
        xi_ei = a_e * u * u * density[i] * 2.0 * radius[i];
        if (do_j) xi_ej = a_e * u * u * density[j] * 2.0 * radius[j];
      }
    }

    // requests only: fix attrition/step sums them over all passes and applies the cap
    if (i < nlocal) add_request(i, xi_ei, xi_a);
    if (do_j) add_request(j, xi_ej, xi_a);

    // R15: the tangential model's dissipated power, half to each surface (a wall's not kept)
    if (heating) {
      const double half = 0.5 * (sidata.P_diss - p_diss_before);
      double * const power = fix_request_power->vector_atom;
      if (i < nlocal) power[i] += half;
      if (do_j) power[j] += half;
    }
  }

  // Base::surfacesClose zeroes the shear; the touch stamp is left stale on purpose:
  // a later touch is a new contact because the stamp is not (that step - 1) + 1.
};

}
}

#endif
