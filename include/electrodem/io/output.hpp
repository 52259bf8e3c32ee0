#pragma once
// Output files: atomic writes, time series, VTK frames, final state. (Stub; see issue #3.)
