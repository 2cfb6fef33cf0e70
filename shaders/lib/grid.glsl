// The work-group size of a compute kernel and its invocation number on the
// dispatch grid (renderer/gpu/dispatch.py dispatch_grid): GL guarantees only
// 65535 groups along one axis, so larger dispatches run rows of groups and
// invocation i = y * width + x, width = gl_NumWorkGroups.x * local size.
// The kernel skips the invocations past its item count. The host sizes the
// grid with the same CURVEPATCH_WORK_GROUP_SIZE (default 64).

#ifndef CURVEPATCH_WORK_GROUP_SIZE
#define CURVEPATCH_WORK_GROUP_SIZE 64
#endif

layout(local_size_x = CURVEPATCH_WORK_GROUP_SIZE) in;

int grid_invocation() {
    int width = int(gl_NumWorkGroups.x * gl_WorkGroupSize.x);
    return int(gl_GlobalInvocationID.y) * width + int(gl_GlobalInvocationID.x);
}
