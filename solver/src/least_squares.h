// Forwards to the problem (energy/) and the minimisers (minimize/) for the tests, which include
// them by this old flat name (tests/ reaches into solver/src); new code includes the folder path.
#pragma once
#include "energy/problem.h"
#include "minimize/cholmod_settings.h"
#include "minimize/complex_preconditioner.h"
#include "minimize/flip_barrier.h"
#include "minimize/minimize.h"
#include "minimize/normal_equations.h"
