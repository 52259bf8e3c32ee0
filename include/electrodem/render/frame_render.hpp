#pragma once
// Pictures of a run (Cairo). (Stub; see issue #3.)
