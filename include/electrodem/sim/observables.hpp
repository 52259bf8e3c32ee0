#pragma once
// Observables of a state: contacts, bonds, clusters, substrate contacts, largest overlap.
// (Stub; see issue #3.)
