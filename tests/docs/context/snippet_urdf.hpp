#pragma once
// docs/adapters.md's URDF block: it includes <tec/robot/urdf.hpp> itself (needs urdfdom;
// skipped without it). Nothing to declare.
