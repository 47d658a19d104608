/*
 * FMI 2.0 Co-Simulation "SetupReset": FeedThrough (ft_model.h) whose fmi2SetupExperiment
 * resets the parameters k and b to their defaults, as 20-sim exports do. A parameter set
 * before fmi2SetupExperiment is lost; fmpy and libcosim set them after it.
 */
#define MODEL_HEADER "../conf/sr_model.h"
#include "../msd/msd2.c"
