/* The classes of a motion task's samples and their records (BSD-3-Clause, part of the `foliated` project).

   Part of one-manifold planning (ManifoldPlanning.h). */

#ifndef FOLIATED_SAMPLE_RECORDER_
#define FOLIATED_SAMPLE_RECORDER_

#include <foliated.h>

#include "foliated/GuidedStateSampler.h"

namespace foliated
{
/** \brief What a configuration is, as far as the sample records are concerned. */
enum class StateClass
{
    /** \brief Valid (collision-free, within the bounds). */
    Valid,
    /** \brief Invalid for the robot alone or its environment (a collision, self-collision, ...). */
    Invalid,
    /** \brief In collision with the manipulated object only. */
    ObjectCollision,
    /** \brief Outside the joint bounds. */
    OutOfBounds
};

/** \brief Classifies and records every sample of a motion task (paper Sec. V-A.3): the one place that maps a
    sample's class to the status of its record (FOLIATED_SAMPLE_* with FOLIATED_STAGE_*).

    Before projection (raw): a valid sample is FOLIATED_SAMPLE_VALID on the manifold and
    FOLIATED_SAMPLE_CONSTRAINT_VIOLATED off it; an object collision is FOLIATED_SAMPLE_OBJECT_COLLISION;
    anything else invalid (out of bounds included: the robot alone is infeasible, whatever the co-parameter)
    is FOLIATED_SAMPLE_ENV_COLLISION. After projection: a projection that did not converge, or ended outside
    the bounds, is FOLIATED_SAMPLE_PROJECTION_FAILED; otherwise valid, object collision or environment
    collision as before projection. A derived class says what a configuration is (classify) and where a
    record goes (record). */
class SampleRecorder : public SampleObserver
{
public:
    /** \brief The class of configuration \a q. */
    virtual StateClass classify(const double *q) = 0;
    /** \brief Stores one record: the configuration, FOLIATED_STAGE_*, FOLIATED_SAMPLE_*. */
    virtual void record(const double *q, int stage, int status) = 0;

    void raw(const double *q, bool onManifold) final
    {
        int status = FOLIATED_SAMPLE_ENV_COLLISION;
        switch (classify(q))
        {
            case StateClass::Valid:
                status = onManifold ? FOLIATED_SAMPLE_VALID : FOLIATED_SAMPLE_CONSTRAINT_VIOLATED;
                break;
            case StateClass::ObjectCollision:
                status = FOLIATED_SAMPLE_OBJECT_COLLISION;
                break;
            case StateClass::Invalid:
            case StateClass::OutOfBounds:
                break;
        }
        record(q, FOLIATED_STAGE_BEFORE, status);
    }

    void projected(const double *q, bool converged) final
    {
        int status = FOLIATED_SAMPLE_PROJECTION_FAILED;
        if (converged)
            switch (classify(q))
            {
                case StateClass::Valid:
                    status = FOLIATED_SAMPLE_VALID;
                    break;
                case StateClass::ObjectCollision:
                    status = FOLIATED_SAMPLE_OBJECT_COLLISION;
                    break;
                case StateClass::OutOfBounds:  // projected outside the joint space: the projection failed
                    break;
                case StateClass::Invalid:
                    status = FOLIATED_SAMPLE_ENV_COLLISION;
                    break;
            }
        record(q, FOLIATED_STAGE_AFTER, status);
    }
};
}  // namespace foliated

#endif
