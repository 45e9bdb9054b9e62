// Forwards to structure/conformal_structure.h for the tests, which include this stage by its old flat name
// (tests/ reaches into solver/src); new code includes the folder path.
#pragma once
#include "structure/conformal_structure.h"
