// Forwards to mesh/repair.h for the tests, which include this stage by its old flat name
// (tests/ reaches into solver/src); new code includes the folder path.
#pragma once
#include "mesh/repair.h"
