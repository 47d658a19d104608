/*
 * "SetupReset": the FeedThrough model (ft_model.h), and fmi2SetupExperiment puts the
 * parameters k and b back to their defaults (2 and 0), as 20-sim exports do.
 */
#include "ft_model.h"

static void sr_reset(MsdState *s)
{
    s->k = 2.0;
    s->b = 0.0;
}
#define MSD_ON_SETUP(s) sr_reset(s)
