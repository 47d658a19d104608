/*
 * FMI 2.0 Co-Simulation "FeedThrough": the wrapper of ../msd/msd2.c around ft_model.h
 * (same wrapper API as msd_model.h, see there).
 */
#define MODEL_HEADER "../conf/ft_model.h"
#include "../msd/msd2.c"
