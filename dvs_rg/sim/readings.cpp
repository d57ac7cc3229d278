// The per-second readings of dvs_rg.sim.session in compiled code (dvs_rg/sim/native.py).
//
// It calls libsumo's C++ API inside the libsumo Python module already loaded in the
// process, so it reads the very simulation that Python steps. Every reading and every
// comparison is the one that SumoSession's Python pass makes, in the same order and in
// double precision (built with -ffp-contract=off), so both give identical episodes.
#include <libsumo/libsumo.h>

#include <exception>
#include <string>
#include <vector>

using libsumo::Edge;
using libsumo::Lane;
using libsumo::Vehicle;

namespace {

struct Readings {
    std::vector<std::string> lanes;  // the state lanes, in state order
    std::vector<std::string> edges;  // every edge, for the halting count
    double threshold;                // TTC threshold (s)
    double lookahead;                // how far ahead a lane's front vehicle looks for its leader (m)
    std::string error;
};

void read_lanes(const Readings& r, double* occupancy, double* speed) {
    for (size_t i = 0; i < r.lanes.size(); ++i) {
        occupancy[i] = Lane::getLastStepOccupancy(r.lanes[i]);
        speed[i] = Lane::getLastStepMeanSpeed(r.lanes[i]);
    }
}

// Vehicles on the state lanes and those whose TTC with their leader is below the threshold:
// SumoSession._conflicts. Lanes list their vehicles back to front; the front vehicle's leader
// beyond the lane comes from getLeader, whose distance excludes the front vehicle's minGap.
void count_conflicts(const Readings& r, long long* vehicles, long long* conflicts) {
    long long n = 0, c = 0;
    for (const std::string& lane : r.lanes) {
        const std::vector<std::string> ids = Lane::getLastStepVehicleIDs(lane);
        if (ids.empty()) {
            continue;
        }
        n += static_cast<long long>(ids.size());
        double s_f = Vehicle::getSpeed(ids[0]);
        for (size_t k = 1; k < ids.size(); ++k) {
            const double s = Vehicle::getSpeed(ids[k]);
            const double closing = s_f - s;
            if (closing > 0.0) {
                const double gap = Vehicle::getLanePosition(ids[k]) - Vehicle::getLength(ids[k]) -
                                   Vehicle::getLanePosition(ids[k - 1]);
                if (gap < r.threshold * closing) {
                    ++c;
                }
            }
            s_f = s;
        }
        const std::pair<std::string, double> leader = Vehicle::getLeader(ids.back(), r.lookahead);
        if (!leader.first.empty()) {
            const double closing = s_f - Vehicle::getSpeed(leader.first);
            if (closing > 0.0 && leader.second + Vehicle::getMinGap(ids.back()) < r.threshold * closing) {
                ++c;
            }
        }
    }
    *vehicles = n;
    *conflicts = c;
}

long long halting(const Readings& r) {
    long long h = 0;
    for (const std::string& edge : r.edges) {
        h += Edge::getLastStepHaltingNumber(edge);
    }
    return h;
}

}  // namespace

extern "C" {

void* dvs_readings_new(const char** lanes, int num_lanes, const char** edges, int num_edges, double threshold,
                       double lookahead) {
    Readings* r = new Readings{{lanes, lanes + num_lanes}, {edges, edges + num_edges}, threshold, lookahead, {}};
    return r;
}

void dvs_readings_free(void* handle) { delete static_cast<Readings*>(handle); }

const char* dvs_readings_error(void* handle) { return static_cast<Readings*>(handle)->error.c_str(); }

// Lane occupancy (%) and mean speed (m/s) into occupancy[] and speed[] (one per state lane).
int dvs_readings_lanes(void* handle, double* occupancy, double* speed) {
    Readings& r = *static_cast<Readings*>(handle);
    try {
        read_lanes(r, occupancy, speed);
        return 0;
    } catch (const std::exception& e) {
        r.error = e.what();
        return 1;
    }
}

// One simulated second: the lane readings, then counts = {vehicles, conflicts, halting}.
int dvs_readings_second(void* handle, double* occupancy, double* speed, long long* counts) {
    Readings& r = *static_cast<Readings*>(handle);
    try {
        read_lanes(r, occupancy, speed);
        count_conflicts(r, &counts[0], &counts[1]);
        counts[2] = halting(r);
        return 0;
    } catch (const std::exception& e) {
        r.error = e.what();
        return 1;
    }
}

}  // extern "C"
