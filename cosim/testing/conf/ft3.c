/*
 * FMI 3.0 Co-Simulation "FeedThrough3": the wrapper of ../msd/msd3.c around ft_model.h
 * (same wrapper API as msd_model.h, see there).
 */
#define MODEL_HEADER "../conf/ft_model.h"
#include "../msd/msd3.c"
