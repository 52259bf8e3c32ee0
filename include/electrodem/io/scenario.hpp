#pragma once
// Scenario files (TOML): parse, validate, derive, echo. (Stub; see issue #3.)
