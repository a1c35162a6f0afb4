/* test_neighbours_portable.c - the neighbour-table tests again, with the
 * plain C lookup a robot runs (on the host, test_neighbours.c uses SSE2:
 * tripatrol/idmatch.h). */
#define TP_IDMATCH_PORTABLE 1
#include "test_neighbours.c"
