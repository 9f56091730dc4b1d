#pragma once

// An independent checker of planned views (issue 9 acceptance): its own
// ray-triangle test (Moeller-Trumbore) and its own frustum, sharing no code
// with core/visibility or core/viewpoints. Owned by the candidates part.
