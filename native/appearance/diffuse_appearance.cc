#include "appearance/diffuse_appearance.h"

// Everything is inline: the diffuse model is the background colour. This file keeps the
// one-file-pair-per-method layout that the fitted methods follow.
