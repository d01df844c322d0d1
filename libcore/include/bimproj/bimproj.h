// SPDX-License-Identifier: Apache-2.0
/**
 * @file bimproj.h
 * @brief The one public C API of libbimproj.
 *
 * Conventions (see DESIGN.md §2):
 *  - Metres, radians, seconds. Timestamps are int64 microseconds.
 *  - A rigid transform `T_a_b` maps points of frame b into frame a: p_a = T_a_b * p_b.
 *    Across this API a transform is `double[16]`, a row-major homogeneous 4x4 matrix
 *    whose last row is (0, 0, 0, 1).
 *  - Every function returns a ::bimproj_status. Functions on a handle also keep a
 *    human-readable message of the last failure, read with the handle's `_last_error`.
 *  - Ownership is said in each `@return` / parameter: "borrowed" pointers stay valid
 *    until the next non-const call on the same handle or until it is freed.
 *  - Handles are not thread-safe; use one handle per thread or lock around it.
 *  - A NULL handle or NULL output pointer is a contract violation and is answered with
 *    ::BIMPROJ_E_INVALID_ARGUMENT (never a crash).
 */
#ifndef BIMPROJ_BIMPROJ_H
#define BIMPROJ_BIMPROJ_H

#include <stddef.h>
#include <stdint.h>

/* The version lives here and only here: CMake and the Python package read it. */
#define BIMPROJ_VERSION_MAJOR 0
#define BIMPROJ_VERSION_MINOR 1
#define BIMPROJ_VERSION_PATCH 0
#define BIMPROJ_VERSION_STRING "0.1.0"
/** ABI version; bumped only when the ABI breaks. Matches the library's SOVERSION. */
#define BIMPROJ_ABI_VERSION 0

#if defined(BIMPROJ_BUILDING_LIBRARY)
#define BIMPROJ_API __attribute__((visibility("default")))
#else
#define BIMPROJ_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ===================================================================== core === */

/** Status codes. The numeric values are pinned: they are part of the ABI. */
typedef enum bimproj_status {
  BIMPROJ_OK = 0,                 /**< success */
  BIMPROJ_E_INVALID_ARGUMENT = 1, /**< NULL pointer, zero/negative size, bad enum */
  BIMPROJ_E_NOT_FINITE = 2,       /**< an input number is NaN or infinite */
  BIMPROJ_E_OUT_OF_RANGE = 3,     /**< an index or value outside its allowed range */
  BIMPROJ_E_IO = 4,               /**< a file could not be opened, read or written */
  BIMPROJ_E_FORMAT = 5,           /**< a file or buffer is truncated, corrupt or of another format */
  BIMPROJ_E_NOT_FOUND = 6,        /**< the thing looked up does not exist */
  BIMPROJ_E_GEOMETRY = 7,         /**< degenerate geometry (collinear polygon, non-rigid matrix) */
  BIMPROJ_E_BUFFER_TOO_SMALL = 8, /**< the caller's buffer is too small; the needed size is returned */
  BIMPROJ_E_NO_MEMORY = 9,        /**< allocation failed */
  BIMPROJ_E_STATE = 10,           /**< the call is not valid in the handle's current state */
  BIMPROJ_E_UNSUPPORTED = 11,     /**< valid request this build cannot serve */
  BIMPROJ_E_INTERNAL = 12         /**< a bug: please report it with the message */
} bimproj_status;

/**
 * @return a static, never-NULL English description of @p status ("unknown status"
 *         for values outside the enum). Not to be freed.
 */
BIMPROJ_API const char* bimproj_status_str(int status);

/** @return the library version, e.g. "0.1.0"; static, not to be freed. */
BIMPROJ_API const char* bimproj_version(void);

/** @return (major << 16) | (minor << 8) | patch of the library at run time. */
BIMPROJ_API uint32_t bimproj_version_number(void);

/**
 * Components whose scalar settings are set by name (`*_set_param`, bimproj_plan_settings_set).
 * Values pinned.
 */
typedef enum bimproj_settings_component {
  BIMPROJ_SETTINGS_ALIGNMENT = 0,      /**< bimproj_alignment_set_param */
  BIMPROJ_SETTINGS_RELOCALIZATION = 1, /**< bimproj_relocalizer_set_param */
  BIMPROJ_SETTINGS_LOCAL_MAP = 2,      /**< bimproj_local_map_set_param */
  BIMPROJ_SETTINGS_SEGMENTATION = 3,   /**< bimproj_plane_set_set_param */
  BIMPROJ_SETTINGS_CAMERA_CHECK = 4,   /**< bimproj_camera_check_set_param */
  BIMPROJ_SETTINGS_PLANNING = 5        /**< bimproj_plan_settings_set */
} bimproj_settings_component;

/** How a setting's value is read. Values pinned. */
typedef enum bimproj_setting_type {
  BIMPROJ_SETTING_REAL = 0,    /**< any finite value in [min, max] */
  BIMPROJ_SETTING_INTEGER = 1, /**< a whole number in [min, max] (0/1 for a flag) */
  BIMPROJ_SETTING_OPTIONAL = 2 /**< finite in [min, max], or NaN = automatic / unset */
} bimproj_setting_type;

/** Number of scalar settings of @p component (::bimproj_settings_component), into @p count. */
BIMPROJ_API bimproj_status bimproj_settings_count(int component, size_t* count);

/**
 * Setting @p index of @p component: the one table the component's setter validates against
 * (so a config parser or a binding reads ranges instead of copying them). Every output may be
 * NULL; strings are static. @p type is a ::bimproj_setting_type; @p default_value is what a new
 * handle holds (NaN for an unset optional); @p unit is "m", "rad", "m^2", "s", "px", ... or ""
 * (a count, a ratio, a flag); @p doc one line. Unknown component ::BIMPROJ_E_INVALID_ARGUMENT,
 * @p index past the count ::BIMPROJ_E_NOT_FOUND.
 */
BIMPROJ_API bimproj_status bimproj_settings_describe(int component, size_t index, const char** name, int* type,
                                                     double* default_value, double* min, double* max, const char** unit,
                                                     const char** doc);

/* ================================================================ transform === */
/*
 * Rigid transforms as row-major double[16]. These functions have no handle; their
 * status says what is wrong. In-place use (output aliasing an input) is allowed.
 */

/** T = identity. */
BIMPROJ_API bimproj_status bimproj_transform_identity(double T[16]);

/**
 * Build T_a_b from a translation [m] and a unit quaternion (w, x, y, z) (rotation b->a).
 * The quaternion is normalised; a norm below 1e-9 is ::BIMPROJ_E_GEOMETRY.
 */
BIMPROJ_API bimproj_status bimproj_transform_from_quaternion(const double t[3], const double q_wxyz[4], double T[16]);

/** Extract the translation [m] and unit quaternion (w >= 0) of a rigid T. */
BIMPROJ_API bimproj_status bimproj_transform_to_quaternion(const double T[16], double t[3], double q_wxyz[4]);

/** Build T from x, y, z [m] and roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)). */
BIMPROJ_API bimproj_status bimproj_transform_from_xyz_rpy(const double xyz[3], const double rpy[3], double T[16]);

/** Check that T is finite and rigid (orthonormal rotation with det +1 within @p tol, last row 0001). */
BIMPROJ_API bimproj_status bimproj_transform_validate(const double T[16], double tol);

/** T_a_c = T_a_b * T_b_c. Both inputs must be rigid (tolerance 1e-6). */
BIMPROJ_API bimproj_status bimproj_transform_compose(const double T_a_b[16], const double T_b_c[16], double T_a_c[16]);

/** T_b_a = inverse(T_a_b), exact for rigid transforms. */
BIMPROJ_API bimproj_status bimproj_transform_inverse(const double T_a_b[16], double T_b_a[16]);

/**
 * p_a[i] = T_a_b * p_b[i] for @p n points stored xyz-interleaved (3n doubles).
 * @p p_a may equal @p p_b. Non-finite points are ::BIMPROJ_E_NOT_FINITE and nothing is written.
 */
BIMPROJ_API bimproj_status bimproj_transform_apply(const double T_a_b[16], const double* p_b, size_t n, double* p_a);

/** Rotation angle [rad] and translation distance [m] between two rigid transforms. */
BIMPROJ_API bimproj_status bimproj_transform_distance(const double T1[16], const double T2[16], double* angle_rad,
                                                      double* translation_m);

/* ================================================================= site map === */
/*
 * The BIM surfaces the robot localises against (DESIGN.md §3.5): planar polygons with
 * semantic labels and GUIDs, plus the triangle mesh, all in the bim frame. The planner
 * builds one and saves it; the daemon and the simulator load it.
 */

/** Semantic labels of surfaces. Values pinned; equal to lcmtypes surface_t.LABEL_*. */
typedef enum bimproj_label {
  BIMPROJ_LABEL_OTHER = 0,
  BIMPROJ_LABEL_WALL = 1,
  BIMPROJ_LABEL_FLOOR = 2,
  BIMPROJ_LABEL_CEILING = 3,
  BIMPROJ_LABEL_DOOR = 4,
  BIMPROJ_LABEL_WINDOW = 5,
  BIMPROJ_LABEL_COLUMN = 6,
  BIMPROJ_LABEL_SLAB = 7,
  BIMPROJ_LABEL_COVERING = 8
} bimproj_label;
#define BIMPROJ_LABEL_COUNT 9

/** @return "wall", "floor", ... for a label, or NULL for a value outside the enum. Static. */
BIMPROJ_API const char* bimproj_label_str(int label);

/** Parse "wall", "floor", ... into @p label. Unknown text is ::BIMPROJ_E_NOT_FOUND. */
BIMPROJ_API bimproj_status bimproj_label_parse(const char* text, int* label);

typedef struct bimproj_site_map bimproj_site_map;

/**
 * Create an empty site map.
 * @param[out] out the new handle; free with bimproj_site_map_free.
 */
BIMPROJ_API bimproj_status bimproj_site_map_new(bimproj_site_map** out);

/** Free a site map. NULL is a no-op. */
BIMPROJ_API void bimproj_site_map_free(bimproj_site_map* map);

/**
 * @return the message of the last failed call on @p map ("" if none; "invalid handle"
 *         for NULL). Borrowed, valid until the next call on the handle.
 */
BIMPROJ_API const char* bimproj_site_map_last_error(const bimproj_site_map* map);

/**
 * Replace the contents of @p map by the site-map file at @p path.
 * On any failure (missing file, wrong magic, unsupported version, truncation, checksum
 * mismatch, out-of-range index, non-finite number) the map is left unchanged.
 */
BIMPROJ_API bimproj_status bimproj_site_map_load(bimproj_site_map* map, const char* path);

/**
 * Write @p map to @p path atomically (temporary file in the same directory, fsync,
 * rename): a reader sees the old file or the new one, never a partial one.
 */
BIMPROJ_API bimproj_status bimproj_site_map_save(const bimproj_site_map* map, const char* path);

/** Set free-text metadata: the model file it came from. Copied. */
BIMPROJ_API bimproj_status bimproj_site_map_set_source(bimproj_site_map* map, const char* source);

/** @return the source text (borrowed), "" if unset or @p map is NULL. */
BIMPROJ_API const char* bimproj_site_map_source(const bimproj_site_map* map);

/**
 * Content hash of the map (surfaces, mesh, source) as 16 lowercase hex characters,
 * written with a terminating NUL into @p buf of @p cap >= 17 bytes.
 */
BIMPROJ_API bimproj_status bimproj_site_map_id(const bimproj_site_map* map, char* buf, size_t cap);

/**
 * Add a planar surface.
 * @param guid IFC GlobalId of the element (non-empty, copied)
 * @param ifc_class IFC class, e.g. "IfcWall" (may be "" , copied)
 * @param label one of ::bimproj_label
 * @param vertices xyz-interleaved vertices of all rings, bim [m]
 * @param num_vertices total vertex count (>= 3)
 * @param ring_start index of each ring's first vertex (ring 0 is the outer boundary,
 *        others are holes, starts strictly increasing, each ring >= 3 vertices);
 *        NULL with @p num_rings 0 means one ring
 * @param num_rings number of rings, or 0 with NULL @p ring_start
 * @param plane_tol largest allowed distance of a vertex from the fitted plane [m]
 * @param[out] index the new surface's index (may be NULL)
 *
 * The plane (unit normal, offset with normal . p = offset) is fitted to the vertices;
 * the normal follows the outer ring's counter-clockwise orientation (Newell). A
 * polygon with (near-)zero area is ::BIMPROJ_E_GEOMETRY; a vertex farther than
 * @p plane_tol from the plane is ::BIMPROJ_E_GEOMETRY.
 */
BIMPROJ_API bimproj_status bimproj_site_map_add_surface(bimproj_site_map* map, const char* guid, const char* ifc_class,
                                                        int label, const double* vertices, size_t num_vertices,
                                                        const uint32_t* ring_start, size_t num_rings, double plane_tol,
                                                        size_t* index);

/** Number of surfaces in @p count. */
BIMPROJ_API bimproj_status bimproj_site_map_surface_count(const bimproj_site_map* map, size_t* count);

/**
 * Read surface @p i.
 * @param[out] guid borrowed NUL-terminated GUID (may be NULL to skip)
 * @param[out] ifc_class borrowed IFC class (may be NULL)
 * @param[out] label its ::bimproj_label (may be NULL)
 * @param[out] normal unit normal (may be NULL)
 * @param[out] offset plane offset [m] (may be NULL)
 * @param[out] area polygon area without holes [m^2] (may be NULL)
 */
BIMPROJ_API bimproj_status bimproj_site_map_surface_get(const bimproj_site_map* map, size_t i, const char** guid,
                                                        const char** ifc_class, int* label, double normal[3],
                                                        double* offset, double* area);

/**
 * Borrow surface @p i's polygon: @p vertices points at 3 * @p num_vertices doubles,
 * @p ring_start at @p num_rings indices. Valid until the next non-const call on @p map.
 */
BIMPROJ_API bimproj_status bimproj_site_map_surface_polygon(const bimproj_site_map* map, size_t i,
                                                            const double** vertices, size_t* num_vertices,
                                                            const uint32_t** ring_start, size_t* num_rings);

/** Index of the first surface whose GUID is @p guid; ::BIMPROJ_E_NOT_FOUND if none. */
BIMPROJ_API bimproj_status bimproj_site_map_find_surface(const bimproj_site_map* map, const char* guid, size_t* index);

/**
 * Nearest surface to point @p p (bim, [m]) by Euclidean distance to its polygon
 * (holes excluded). @p label_mask: bit (1 << label) set for each label to consider,
 * 0 = all labels. ::BIMPROJ_E_NOT_FOUND if no surface qualifies.
 */
BIMPROJ_API bimproj_status bimproj_site_map_nearest_surface(const bimproj_site_map* map, const double p[3],
                                                            uint32_t label_mask, size_t* index, double* distance);

/**
 * Set the triangle mesh (copied), replacing any previous one.
 * @param vertices 3 * @p num_vertices doubles, bim [m]
 * @param triangles 3 * @p num_triangles vertex indices (< num_vertices)
 * @param triangle_element per-triangle element index into the element list, or NULL
 * @param element_guids @p num_elements GUID strings (may be NULL with 0)
 */
BIMPROJ_API bimproj_status bimproj_site_map_set_mesh(bimproj_site_map* map, const double* vertices, size_t num_vertices,
                                                     const uint32_t* triangles, size_t num_triangles,
                                                     const uint32_t* triangle_element, const char* const* element_guids,
                                                     size_t num_elements);

/**
 * Borrow the mesh arrays. Pointers are NULL when the mesh is empty; @p triangle_element
 * is NULL when no element indices were set. Valid until the next non-const call.
 */
BIMPROJ_API bimproj_status bimproj_site_map_mesh(const bimproj_site_map* map, const double** vertices,
                                                 size_t* num_vertices, const uint32_t** triangles,
                                                 size_t* num_triangles, const uint32_t** triangle_element);

/** Number of mesh elements and element @p i's GUID (borrowed). */
BIMPROJ_API bimproj_status bimproj_site_map_element_count(const bimproj_site_map* map, size_t* count);
BIMPROJ_API bimproj_status bimproj_site_map_element_guid(const bimproj_site_map* map, size_t i, const char** guid);

/**
 * Axis-aligned bounds of all surfaces and the mesh, bim [m].
 * ::BIMPROJ_E_STATE for an empty map.
 */
BIMPROJ_API bimproj_status bimproj_site_map_bounds(const bimproj_site_map* map, double min_xyz[3], double max_xyz[3]);

/*
 * Planar faces of tessellated elements, for the site map (docs/plan.md "Site map"): per
 * element, vertices welded (@p weld_tol), triangles grouped greedily by coplanarity (largest
 * first; normals within @p normal_tol_rad, vertices within @p plane_tol of the group's plane),
 * split into edge-connected components; each component's boundary (T-junctions split,
 * collinear vertices dropped) chained into rings: the counter-clockwise ring of largest area
 * about the normal is the outer boundary, clockwise rings inside it are holes. Components and
 * faces below @p min_area [m^2] are dropped.
 */
typedef struct bimproj_faces bimproj_faces;

/** A new, empty face set; free with bimproj_faces_free. */
BIMPROJ_API bimproj_status bimproj_faces_new(bimproj_faces** out);

/** Free a face set. NULL is a no-op. */
BIMPROJ_API void bimproj_faces_free(bimproj_faces* faces);

/** @return the last error message of @p faces (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_faces_last_error(const bimproj_faces* faces);

/**
 * Extract the faces of @p num_elements elements, replacing the previous result.
 * @param vertices 3 * @p num_vertices doubles, bim [m], every element's vertices in turn
 * @param triangles 3 * @p num_triangles indices, each relative to its element's first vertex
 * @param element_vertex_start, element_triangle_start @p num_elements + 1 entries each:
 *        element e owns vertices [vs[e], vs[e+1]) and triangles [ts[e], ts[e+1])
 *        (non-decreasing, from 0 to the totals)
 * @param num_threads worker threads for this call (0 = the machine's cores), joined before it
 *        returns; the result does not depend on it
 * Faces come element by element in element order. A non-finite vertex is
 * ::BIMPROJ_E_NOT_FINITE, a bad start or index ::BIMPROJ_E_OUT_OF_RANGE, a tolerance that is
 * not positive and finite ::BIMPROJ_E_INVALID_ARGUMENT; then the previous result is cleared.
 */
BIMPROJ_API bimproj_status bimproj_faces_extract(bimproj_faces* faces, const double* vertices, size_t num_vertices,
                                                 const uint32_t* triangles, size_t num_triangles,
                                                 const uint32_t* element_vertex_start,
                                                 const uint32_t* element_triangle_start, size_t num_elements,
                                                 double weld_tol, double normal_tol_rad, double plane_tol,
                                                 double min_area, uint32_t num_threads);

/**
 * Borrow the last result (valid until the next non-const call on @p faces): @p num_faces faces,
 * per face @p face_element (its element index) and @p face_data (5 doubles: unit normal x, y, z,
 * offset with normal . p = offset [m], area [m^2]); face f's rings are
 * [face_ring_start[f], face_ring_start[f+1]) (num_faces + 1 entries; the outer ring first, CCW
 * about the normal, then holes), ring r's points [ring_start[r], ring_start[r+1])
 * (num_rings + 1 entries) in @p points (3 doubles each, bim [m]).
 */
BIMPROJ_API bimproj_status bimproj_faces_result(const bimproj_faces* faces, size_t* num_faces,
                                                const uint32_t** face_element, const double** face_data,
                                                const uint32_t** face_ring_start, size_t* num_rings,
                                                const uint32_t** ring_start, size_t* num_points, const double** points);

/*
 * Hidden faces of the site-map extraction (docs/plan.md "Site map"): faces no sensor can see
 * (a wall end buried in its neighbour, a face coincident with another element's face) are
 * left out of the map. A face's probes are up to grid x grid points over its polygon (outer
 * ring minus holes; the ring's vertices pulled 10 % towards its centroid when no grid point
 * falls inside), @p offset in front of it along its normal. A probe is inside a solid when it
 * lies in the solid's bounding box (1e-9 m slack) and the generalised winding number of the
 * solid's triangles there exceeds 0.5. The caller decides from the counts (share = inside /
 * probes against its threshold).
 */
typedef struct bimproj_occluders bimproj_occluders;

/**
 * The structural solids as occluders (copied).
 * @param vertices 3 * @p num_vertices doubles, bim [m]
 * @param triangles 3 * @p num_triangles vertex indices (< num_vertices)
 * @param triangle_solid per triangle its solid (< num_solids)
 * @param solid_key per solid a key (e.g. its element's GUID index): a face is never tested
 *        against solids carrying its own key
 * @param[out] out the new handle; free with bimproj_occluders_free. NULL on failure.
 * A bad index is ::BIMPROJ_E_OUT_OF_RANGE, a non-finite vertex ::BIMPROJ_E_NOT_FINITE.
 * A solid with no triangles holds nothing; no solids at all is allowed (nothing is hidden).
 */
BIMPROJ_API bimproj_status bimproj_occluders_new(const double* vertices, size_t num_vertices, const uint32_t* triangles,
                                                 size_t num_triangles, const uint32_t* triangle_solid,
                                                 const uint32_t* solid_key, size_t num_solids, bimproj_occluders** out);

/** Free an occluder set. NULL is a no-op. */
BIMPROJ_API void bimproj_occluders_free(bimproj_occluders* occ);

/** @return the last error message of @p occ (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_occluders_last_error(const bimproj_occluders* occ);

/**
 * Test @p num_faces faces.
 * @param normals 3 per face: its outward normal (unit; it also spans the probe grid's plane)
 * @param face_key per face the key of its own element (BIMPROJ_NO_ELEMENT: none)
 * @param points 3 * @p num_points doubles: every ring's vertices, bim [m]
 * @param ring_start @p num_rings + 1 indices into @p points (ring r is
 *        [ring_start[r], ring_start[r+1]), non-decreasing, ring_start[num_rings] = num_points)
 * @param face_ring_start @p num_faces + 1 indices into the rings (face f's rings are
 *        [face_ring_start[f], face_ring_start[f+1]), the first its outer ring, then holes)
 * @param grid probe grid per side, 1..64
 * @param offset probe distance in front of the face [m], finite
 * @param num_threads worker threads for this call (0 = the machine's cores); joined before
 *        the call returns
 * @param[out] probes, inside per face: probe count and how many lie inside another solid
 * @param[out] by_solid per face the lowest-index solid holding any probe, or
 *        BIMPROJ_NO_ELEMENT
 * A face without rings or an outer ring of fewer than 3 points is ::BIMPROJ_E_INVALID_ARGUMENT,
 * bad starts ::BIMPROJ_E_OUT_OF_RANGE, a non-finite input ::BIMPROJ_E_NOT_FINITE, a zero normal
 * ::BIMPROJ_E_GEOMETRY; then nothing is written.
 */
BIMPROJ_API bimproj_status bimproj_occluders_hidden_faces(
    bimproj_occluders* occ, const double* normals, const uint32_t* face_key, size_t num_faces, const double* points,
    size_t num_points, const uint32_t* ring_start, size_t num_rings, const uint32_t* face_ring_start, uint32_t grid,
    double offset, uint32_t num_threads, uint32_t* probes, uint32_t* inside, uint32_t* by_solid);

/* ============================================================== planning === */
/*
 * Planning geometry (DESIGN.md §3.2–3.4, paper §3.1): a scene of BIM elements as triangle
 * meshes; for each projection object its base surfaces (contact with candidate elements,
 * FCL on the meshes), its layout outline on each base (eq. 2 projection + exact 2-D
 * union) with marks; then navigation goals on the floor (paper §3.1.2).
 *
 * Coordinates in and out are bim [m]; inside, the scene works relative to the bounding-box
 * centre of its first element, so models 1e5 m from the origin keep sub-micrometre detail.
 * Results live in the scene and are borrowed: valid until the next call that changes the
 * scene or recomputes (add_element, find_bases, plan_goals) or until it is freed.
 */

/** Element roles (bit mask). PROJECTION excludes the others. Values pinned. */
#define BIMPROJ_ROLE_CANDIDATE 1u  /**< may carry a projection (wall, slab, column, covering) */
#define BIMPROJ_ROLE_OBSTACLE 2u   /**< the robot body must not touch it (walls, columns, furniture) */
#define BIMPROJ_ROLE_PROJECTION 4u /**< to be laid out; not built yet, so never an obstacle or occluder */

/** Per-object status after bimproj_scene_find_bases. Values pinned. */
typedef enum bimproj_object_status {
  BIMPROJ_OBJECT_OK = 0,     /**< one or more bases */
  BIMPROJ_OBJECT_NO_BASE = 1 /**< touches no candidate face within the tolerance */
} bimproj_object_status;

/** Why a sample or an object was rejected by the goal search. Values pinned. */
typedef enum bimproj_reason {
  BIMPROJ_REASON_OK = 0,
  BIMPROJ_REASON_COLLIDING = 1,   /**< robot footprint hits an obstacle at every yaw that would view it */
  BIMPROJ_REASON_OUT_OF_VIEW = 2, /**< no yaw puts the whole outline inside the projector FOV */
  BIMPROJ_REASON_OCCLUDED = 3,    /**< an element blocks the line of sight */
  BIMPROJ_REASON_TOO_OBLIQUE = 4, /**< incidence above max_incidence, or projector behind the surface */
  BIMPROJ_REASON_TOO_FAR = 5,     /**< farther than max_distance */
  BIMPROJ_REASON_NO_BASE = 6      /**< the object has no base surface */
} bimproj_reason;

/** Overall outcome of bimproj_scene_plan_goals. Values pinned. */
typedef enum bimproj_goals_outcome {
  BIMPROJ_GOALS_COMPLETE = 0,       /**< every object with a base is served */
  BIMPROJ_GOALS_PARTIAL = 1,        /**< some objects served; see bimproj_scene_goal_object */
  BIMPROJ_GOALS_NONE_SERVED = 2,    /**< free samples exist, none serves an object */
  BIMPROJ_GOALS_NO_FREE_SAMPLE = 3, /**< the footprint collides everywhere (fits nowhere) */
  BIMPROJ_GOALS_NO_TARGETS = 4      /**< no projection object has a base */
} bimproj_goals_outcome;

/** @return "ok", "colliding", "out of view", ... for a ::bimproj_reason; NULL outside the enum. Static. */
BIMPROJ_API const char* bimproj_reason_str(int reason);

typedef struct bimproj_plan_settings bimproj_plan_settings;

/**
 * Create planning settings with their defaults:
 *  contact_tolerance 0.003 m, coplanar_angle 1° (rad), coplanar_distance 0.002 m,
 *  min_contact_area 1e-6 m², mark_offset 0.03 m, region_margin 2.0 m, grid_resolution 0.5 m,
 *  yaw_step 5° (rad), max_samples 100000, floor_z NaN (= the first candidate below the
 *  objects), robot_clearance 0.05 m, robot_height 0.6 m (robot body height band above the floor),
 *  max_distance 5.0 m, max_incidence 60° (rad), max_incidence_floor NaN (= max_incidence; for
 *  bases facing up within 10° of +z), pitch_min 0, pitch_max 0 (rad: the stand pose's body
 *  pitch range about base y, positive = nose down; 0, 0 = level only), pitch_step 5° (rad),
 *  los_end_margin 0.02 m, los_points 16, stop_position_tolerance 0.10 m and stop_yaw_tolerance
 *  0.05 rad (an outline is in view only if it stays in the frame over that arrival error),
 *  start_x / start_y NaN (no start: goals in set-cover order);
 *  footprint 0.7 x 0.4 m rectangle centred on the base origin (Go1-like);
 *  T_base_projector: 0.15 m ahead, 0.55 m up, optical axis forward pitched up 15°;
 *  FOV 68.75° x 51.57° (1.2 x 0.9 rad).
 * The base frame sits on the floor under the robot centre: x forward, y left, z up.
 * @param[out] out free with bimproj_plan_settings_free.
 */
BIMPROJ_API bimproj_status bimproj_plan_settings_new(bimproj_plan_settings** out);
/** Free settings. NULL is a no-op. */
BIMPROJ_API void bimproj_plan_settings_free(bimproj_plan_settings* settings);
/** @return last error message on @p settings (borrowed; "" if none, "invalid handle (NULL)" for NULL). */
BIMPROJ_API const char* bimproj_plan_settings_last_error(const bimproj_plan_settings* settings);

/**
 * Set a scalar setting by name (list above; angles in rad, lengths in m).
 * Unknown name ::BIMPROJ_E_NOT_FOUND; NaN where not allowed (only floor_z, start_x, start_y,
 * max_incidence_floor accept NaN) or Inf ::BIMPROJ_E_NOT_FINITE; outside its range ::BIMPROJ_E_OUT_OF_RANGE
 * (also robot_clearance >= robot_height). A failed set changes nothing.
 */
BIMPROJ_API bimproj_status bimproj_plan_settings_set(bimproj_plan_settings* settings, const char* name, double value);
/** Read a scalar setting by name. Unknown name ::BIMPROJ_E_NOT_FOUND. */
BIMPROJ_API bimproj_status bimproj_plan_settings_get(const bimproj_plan_settings* settings, const char* name,
                                                     double* value);
/** Number of scalar settings, and the name of setting @p i (static string) for listing. */
BIMPROJ_API size_t bimproj_plan_settings_count(void);
BIMPROJ_API const char* bimproj_plan_settings_name(size_t i);

/**
 * Robot footprint polygon in the base frame, @p num_points xy pairs [m] (copied). Must be
 * >= 3 finite points (::BIMPROJ_E_INVALID_ARGUMENT / ::BIMPROJ_E_NOT_FINITE), convex with
 * non-zero area (::BIMPROJ_E_GEOMETRY); either orientation.
 */
BIMPROJ_API bimproj_status bimproj_plan_settings_set_footprint(bimproj_plan_settings* settings, const double* xy,
                                                               size_t num_points);
/** Borrow the footprint (counter-clockwise xy pairs); valid until the next set on @p settings. */
BIMPROJ_API bimproj_status bimproj_plan_settings_get_footprint(const bimproj_plan_settings* settings, const double** xy,
                                                               size_t* num_points);
/** Projector mount T_base_projector (row-major 4x4, rigid within 1e-6, OpenCV camera axes). */
BIMPROJ_API bimproj_status bimproj_plan_settings_set_T_base_projector(bimproj_plan_settings* settings,
                                                                      const double T_base_projector[16]);
BIMPROJ_API bimproj_status bimproj_plan_settings_get_T_base_projector(const bimproj_plan_settings* settings,
                                                                      double T_base_projector[16]);
/** Symmetric pinhole FOV: full horizontal and vertical angles [rad], each in [1°, 170°]. */
BIMPROJ_API bimproj_status bimproj_plan_settings_set_fov(bimproj_plan_settings* settings, double hfov_rad,
                                                         double vfov_rad);
/** FOV from intrinsics [px]: fx, fy > 0, principal point inside the width x height image. */
BIMPROJ_API bimproj_status bimproj_plan_settings_set_intrinsics(bimproj_plan_settings* settings, double fx, double fy,
                                                                double cx, double cy, double width, double height);
/** The FOV as bounds of x/z and y/z in the projector frame: tan_bounds = {x_min, x_max, y_min, y_max}. */
BIMPROJ_API bimproj_status bimproj_plan_settings_get_fov_bounds(const bimproj_plan_settings* settings,
                                                                double tan_bounds[4]);

typedef struct bimproj_scene bimproj_scene;

/** Create an empty scene. @param[out] out free with bimproj_scene_free. */
BIMPROJ_API bimproj_status bimproj_scene_new(bimproj_scene** out);
/** Free a scene. NULL is a no-op. */
BIMPROJ_API void bimproj_scene_free(bimproj_scene* scene);
/** @return last error message (borrowed; "" if none, "invalid handle (NULL)" for NULL). */
BIMPROJ_API const char* bimproj_scene_last_error(const bimproj_scene* scene);

/**
 * Add one element (copied) and drop earlier results.
 * @param guid non-empty, unique in the scene (a repeat is ::BIMPROJ_E_INVALID_ARGUMENT)
 * @param label IFC class or label text, e.g. "IfcWall" (not NULL, may be "")
 * @param role BIMPROJ_ROLE_* mask: CANDIDATE and/or OBSTACLE, or PROJECTION alone
 * @param vertices 3 * @p num_vertices doubles, bim [m]; NaN/Inf ::BIMPROJ_E_NOT_FINITE, a
 *        coordinate beyond +-1e9 m ::BIMPROJ_E_OUT_OF_RANGE (a damaged model, not a building)
 * @param triangles 3 * @p num_triangles vertex indices; >= num_vertices ::BIMPROJ_E_OUT_OF_RANGE
 * @param[out] index the element's index (may be NULL)
 * Fewer than 3 vertices or no triangle (empty mesh) is ::BIMPROJ_E_INVALID_ARGUMENT; a mesh
 * whose triangles all have zero area is ::BIMPROJ_E_GEOMETRY. On error nothing changes.
 */
BIMPROJ_API bimproj_status bimproj_scene_add_element(bimproj_scene* scene, const char* guid, const char* label,
                                                     uint32_t role, const double* vertices, size_t num_vertices,
                                                     const uint32_t* triangles, size_t num_triangles, size_t* index);
/** Number of elements. */
BIMPROJ_API bimproj_status bimproj_scene_element_count(const bimproj_scene* scene, size_t* count);
/** Element @p i: GUID and label (borrowed, may pass NULL to skip) and role. */
BIMPROJ_API bimproj_status bimproj_scene_element_get(const bimproj_scene* scene, size_t i, const char** guid,
                                                     const char** label, uint32_t* role);
/** Index of the element with @p guid; unknown GUID ::BIMPROJ_E_NOT_FOUND. */
BIMPROJ_API bimproj_status bimproj_scene_find_element(const bimproj_scene* scene, const char* guid, size_t* index);
/** The scene's internal origin, bim [m] (::BIMPROJ_E_STATE while empty). */
BIMPROJ_API bimproj_status bimproj_scene_origin(const bimproj_scene* scene, double origin[3]);

/**
 * Base search and layout geometry for every PROJECTION element (in the order added).
 * For each: candidates whose AABB (broad phase) is within contact_tolerance, FCL mesh
 * distance <= contact_tolerance (0 when intersecting); on each such element the face (coplanar
 * triangles, outward by the solid's winding; open meshes face the object) whose plane the
 * object reaches within the tolerance and whose polygon the object's projection overlaps most
 * (at least min_contact_area). Outline = union of the eq. 2 projections of all object triangles.
 * ::BIMPROJ_E_STATE when the scene has no element. @p settings may be NULL (defaults).
 */
BIMPROJ_API bimproj_status bimproj_scene_find_bases(bimproj_scene* scene, const bimproj_plan_settings* settings);
/** Number of projection objects (valid after find_bases, else ::BIMPROJ_E_STATE). */
BIMPROJ_API bimproj_status bimproj_scene_object_count(const bimproj_scene* scene, size_t* count);
/**
 * Object @p k: its element index, ::bimproj_object_status, number of bases and number of
 * candidate elements in contact (some contacts may carry no face, e.g. edge contacts).
 * Out-parameters may be NULL. Unknown @p k ::BIMPROJ_E_OUT_OF_RANGE.
 */
BIMPROJ_API bimproj_status bimproj_scene_object_get(const bimproj_scene* scene, size_t k, size_t* element, int* status,
                                                    size_t* num_bases, size_t* num_contacts);
/** Element index of the @p c-th candidate in contact with object @p k. */
BIMPROJ_API bimproj_status bimproj_scene_object_contact(const bimproj_scene* scene, size_t k, size_t c,
                                                        size_t* element);
/** Object index of the projection element with @p guid (::BIMPROJ_E_NOT_FOUND if none). */
BIMPROJ_API bimproj_status bimproj_scene_find_object(const bimproj_scene* scene, const char* guid, size_t* k);
/**
 * Base @p b of object @p k: base element index, plane (unit @p normal pointing away from
 * the base element into the room, @p offset with normal . p = offset, bim [m]), the FCL
 * gap @p distance [m] (0 when intersecting) and the outline area on the face @p overlap_area
 * [m²]. Out-parameters may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_scene_base_get(const bimproj_scene* scene, size_t k, size_t b, size_t* element,
                                                  double normal[3], double* offset, double* distance,
                                                  double* overlap_area);
/**
 * Borrow the contact face polygon of base (@p k, @p b): @p vertices xyz-interleaved bim [m],
 * rings starting at @p ring_start (outer rings counter-clockwise about the normal, holes
 * clockwise; each outer ring is followed by its holes).
 */
BIMPROJ_API bimproj_status bimproj_scene_base_face(const bimproj_scene* scene, size_t k, size_t b,
                                                   const double** vertices, size_t* num_vertices,
                                                   const uint32_t** ring_start, size_t* num_rings);
/** Borrow the layout outline on base (@p k, @p b), same layout as bimproj_scene_base_face. */
BIMPROJ_API bimproj_status bimproj_scene_base_outline(const bimproj_scene* scene, size_t k, size_t b,
                                                      const double** vertices, size_t* num_vertices,
                                                      const uint32_t** ring_start, size_t* num_rings);
/**
 * Marks of base (@p k, @p b), bim: @p centre (centre cross, area centroid of the outline),
 * unit in-plane @p text_dir (horizontal on walls, reading left to right facing the wall;
 * along the nearest face edge on floors and ceilings) and @p text_up (normal x text_dir),
 * @p label_anchor above and @p id_anchor below the outline by mark_offset. NULL skips.
 */
BIMPROJ_API bimproj_status bimproj_scene_base_marks(const bimproj_scene* scene, size_t k, size_t b, double centre[3],
                                                    double text_dir[3], double text_up[3], double label_anchor[3],
                                                    double id_anchor[3]);

/**
 * Navigation goals for the objects of the last find_bases (run first if needed).
 * Feasible region: union of the objects' xy bounding boxes grown by region_margin; samples
 * every grid_resolution; at each sample and yaw (yaw_step) the footprint prism
 * [robot_clearance, robot_height] above the floor is checked against OBSTACLE elements
 * (FCL); the FOV cost of a yaw is the largest normalised image offset of any outline point;
 * then distance, incidence and line of sight (segments to up to los_points outline points,
 * against CANDIDATE/OBSTACLE triangles). Goals by greedy set cover (most objects per goal
 * first, ties to the lower score = 0.5 mean distance/max_distance + 0.5 mean
 * incidence/max_incidence), each with the most central free yaw; ordered by travel distance
 * from (start_x, start_y) when set (exact up to 8 goals, nearest neighbour beyond).
 * Returns ::BIMPROJ_OK whenever the search ran; read bimproj_scene_goals_outcome for
 * whether goals were found (e.g. ::BIMPROJ_GOALS_NO_FREE_SAMPLE when the footprint fits
 * nowhere). Errors: ::BIMPROJ_E_OUT_OF_RANGE grid above max_samples; ::BIMPROJ_E_STATE no
 * floor below the objects (set floor_z) or empty scene. @p settings may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_scene_plan_goals(bimproj_scene* scene, const bimproj_plan_settings* settings);
/**
 * Outcome (::bimproj_goals_outcome), its one-line @p message (borrowed) and the floor height
 * used [m]. ::BIMPROJ_E_STATE before plan_goals.
 */
BIMPROJ_API bimproj_status bimproj_scene_goals_outcome(const bimproj_scene* scene, int* outcome, const char** message,
                                                       double* floor_z);
/** Number of goals (in travel order). */
BIMPROJ_API bimproj_status bimproj_scene_goal_count(const bimproj_scene* scene, size_t* count);
/**
 * Goal @p g: bim @p x, @p y [m], @p yaw [rad] of the base frame, @p score (lower is
 * better), and the object indices it serves (borrowed @p objects, @p num_objects).
 */
BIMPROJ_API bimproj_status bimproj_scene_goal_get(const bimproj_scene* scene, size_t g, double* x, double* y,
                                                  double* yaw, double* score, const uint32_t** objects,
                                                  size_t* num_objects);
/**
 * Body pitch of goal @p g [rad]: rotation about the base y axis (positive = nose down), within
 * [pitch_min, pitch_max]; the stand pose is T_bim_base = Trans(x, y, floor_z) · Rz(yaw) · Ry(pitch),
 * so the projector is at T_bim_base · T_base_projector. The most central pose over yaw and pitch
 * is chosen, the pitch nearest to level among equals.
 */
BIMPROJ_API bimproj_status bimproj_scene_goal_pitch(const bimproj_scene* scene, size_t g, double* pitch);
/**
 * Per object after plan_goals: ::bimproj_reason (OK when served, else the furthest check it
 * passed at any sample, NO_BASE without base) and the serving goal index or -1.
 */
BIMPROJ_API bimproj_status bimproj_scene_goal_object(const bimproj_scene* scene, size_t k, int* reason, int* goal);
/**
 * Per served object after plan_goals: @p at_edge 1 when no stand keeps its outline inside the
 * frame over the stopping tolerance (stop_position_tolerance, stop_yaw_tolerance), so it is
 * served at the exact goal pose only and a real stop may clip it; 0 otherwise (and when not served).
 */
BIMPROJ_API bimproj_status bimproj_scene_goal_object_at_edge(const bimproj_scene* scene, size_t k, int* at_edge);
/**
 * Borrow every sample: @p xy_yaw 3 doubles per sample (bim x, y [m]; yaw [rad] or NaN when
 * it serves nothing), @p status one ::bimproj_reason each (OK = serves >= 1 object alone),
 * @p goal the goal index or -1, @p object_reason num_samples x num_objects reasons row-major.
 * Pointers are NULL when there are no samples.
 */
BIMPROJ_API bimproj_status bimproj_scene_samples(const bimproj_scene* scene, const double** xy_yaw,
                                                 const int32_t** status, const int32_t** goal,
                                                 const int32_t** object_reason, size_t* num_samples,
                                                 size_t* num_objects);
/**
 * The floor the next bimproj_scene_plan_goals may stand the robot on: @p num_triangles
 * triangles, 6 doubles each (x0 y0 x1 y1 x2 y2, bim frame [m]; the walkable faces of one floor
 * seen from above). Samples of the feasible region outside them are no stands (a region grown
 * through an outer wall reaches outdoors). 0 triangles (@p xy may be NULL): anywhere, the
 * default. Errors (the area is unchanged): ::BIMPROJ_E_INVALID_ARGUMENT NULL @p xy with a
 * count, ::BIMPROJ_E_NOT_FINITE NaN/Inf, ::BIMPROJ_E_OUT_OF_RANGE beyond 1e7 m,
 * ::BIMPROJ_E_GEOMETRY only zero-area triangles.
 */
BIMPROJ_API bimproj_status bimproj_scene_set_stand_area(bimproj_scene* scene, const double* xy, size_t num_triangles);
/** Triangles of the stand area set (0: none, stands anywhere in the region). */
BIMPROJ_API bimproj_status bimproj_scene_stand_area_size(const bimproj_scene* scene, size_t* num_triangles);
/** Borrow the feasible region: xy pairs bim [m], rings as in bimproj_scene_base_face. */
BIMPROJ_API bimproj_status bimproj_scene_region(const bimproj_scene* scene, const double** xy, size_t* num_points,
                                                const uint32_t** ring_start, size_t* num_rings);

/* ============================================================ perception === */
/*
 * DESIGN.md §4.1-4.3, paper §3.2.1. Three handles, used in this order:
 *   bimproj_local_map  — odometry poses + LiDAR sweeps -> voxel-filtered map points (map frame)
 *   bimproj_plane_set  — planes segmented from a map (or added by hand), labelled and
 *                        classified solid / door / window
 *   bimproj_alignment  — T_bim_map from a plane set and a ::bimproj_site_map (eqs. 3-5)
 * Settings are named doubles (`_set_param` / `_get_param`); unknown names are
 * ::BIMPROJ_E_NOT_FOUND, NaN/Inf ::BIMPROJ_E_NOT_FINITE, values outside the documented
 * range ::BIMPROJ_E_OUT_OF_RANGE, and the setting is left unchanged.
 */

typedef struct bimproj_local_map bimproj_local_map;

/** Create an empty local map. @param[out] out free with bimproj_local_map_free. */
BIMPROJ_API bimproj_status bimproj_local_map_new(bimproj_local_map** out);
/** Free a local map. NULL is a no-op. */
BIMPROJ_API void bimproj_local_map_free(bimproj_local_map* map);
/** @return the last failure's message (borrowed; "" if none; "invalid handle (NULL)" for NULL). */
BIMPROJ_API const char* bimproj_local_map_last_error(const bimproj_local_map* map);

/**
 * Set a setting by name. Names (default, unit):
 *  voxel_size (0.05 m) · max_points (2e6 voxels; beyond it the oldest, then furthest, are dropped) ·
 *  keep_radius (30 m from the robot; 0 = keep all) · min_range (0.3 m) · max_range (80 m) ·
 *  max_linear_speed (3 m/s) · max_angular_speed (3 rad/s): faster odometry is a jump ·
 *  max_pose_gap (0.5 s): poses farther apart are not interpolated · max_extrapolation (0.02 s) ·
 *  max_time_offset (1 s) · max_voxel_samples (20) · icp_enable (0; 1 = scan-to-map
 *  point-to-plane ICP on each sweep, O(map) per sweep) · icp_max_iterations (15) ·
 *  icp_max_correspondence (0.3 m) · icp_min_map_points (2000) · icp_max_correction (0.5 m) ·
 *  icp_max_correction_angle (0.1 rad).
 * Changing voxel_size on a non-empty map is ::BIMPROJ_E_STATE (clear it first).
 */
BIMPROJ_API bimproj_status bimproj_local_map_set_param(bimproj_local_map* map, const char* name, double value);
BIMPROJ_API bimproj_status bimproj_local_map_get_param(const bimproj_local_map* map, const char* name, double* value);

/** Set the LiDAR mounting T_base_lidar (rigid, tolerance 1e-6). Default identity. */
BIMPROJ_API bimproj_status bimproj_local_map_set_extrinsics(bimproj_local_map* map, const double T_base_lidar[16]);

/**
 * Add an odometry pose T_map_base at @p utime [us]. Poses must be strictly newer than the
 * previous accepted one and within the speed limits; otherwise ::BIMPROJ_E_OUT_OF_RANGE,
 * the pose is not used and BIMPROJ_LOCAL_MAP_STAT_ODOMETRY_REJECTED counts it (an odometry
 * jump leaves a hole no scan can be placed in). Non-rigid/NaN: ::BIMPROJ_E_GEOMETRY /
 * ::BIMPROJ_E_NOT_FINITE, also counted.
 */
BIMPROJ_API bimproj_status bimproj_local_map_add_odometry(bimproj_local_map* map, int64_t utime,
                                                          const double T_map_base[16]);

/**
 * Add one LiDAR sweep.
 * @param utime sweep time [us]; point i was measured at utime + time_offsets[i]
 * @param points_lidar 3 * @p n floats, lidar frame [m]
 * @param time_offsets @p n floats [s] (NULL: all points at @p utime, no deskewing)
 * Each point is placed with the odometry pose interpolated at its own time (deskewing),
 * composed with T_base_lidar and the ICP correction. NaN/Inf points and points outside
 * [min_range, max_range] are dropped and counted. Errors, with the map unchanged:
 * @p n == 0 ::BIMPROJ_E_INVALID_ARGUMENT; every point NaN/Inf ::BIMPROJ_E_NOT_FINITE; no point
 * in range or a time offset beyond max_time_offset ::BIMPROJ_E_OUT_OF_RANGE; no odometry
 * covering the sweep ::BIMPROJ_E_STATE.
 */
BIMPROJ_API bimproj_status bimproj_local_map_add_scan(bimproj_local_map* map, int64_t utime, const float* points_lidar,
                                                      size_t n, const float* time_offsets);

/**
 * Borrow the map: @p points 3 * @p n floats (map frame [m], one averaged point per voxel) and
 * @p view_dirs 3 * @p n floats (sums of unit point-to-sensor directions; may be NULL to skip).
 * Valid until the next non-const call on @p map.
 */
BIMPROJ_API bimproj_status bimproj_local_map_points(const bimproj_local_map* map, const float** points,
                                                    const float** view_dirs, size_t* n);

/** Indices of bimproj_local_map_stats' output (pinned; new ones are appended). */
enum {
  BIMPROJ_LOCAL_MAP_STAT_SCANS_ADDED = 0,
  BIMPROJ_LOCAL_MAP_STAT_SCANS_REJECTED = 1,
  BIMPROJ_LOCAL_MAP_STAT_POINTS_IN = 2,
  BIMPROJ_LOCAL_MAP_STAT_POINTS_NON_FINITE = 3,
  BIMPROJ_LOCAL_MAP_STAT_POINTS_OUT_OF_RANGE = 4,
  BIMPROJ_LOCAL_MAP_STAT_DROPPED_CAP = 5,
  BIMPROJ_LOCAL_MAP_STAT_DROPPED_RADIUS = 6,
  BIMPROJ_LOCAL_MAP_STAT_ODOMETRY_ACCEPTED = 7,
  BIMPROJ_LOCAL_MAP_STAT_ODOMETRY_REJECTED = 8,
  BIMPROJ_LOCAL_MAP_STAT_ICP_APPLIED = 9,
  BIMPROJ_LOCAL_MAP_STAT_ICP_REFUSED = 10,
  BIMPROJ_LOCAL_MAP_STAT_POINTS = 11,
  BIMPROJ_LOCAL_MAP_STAT_COUNT = 12
};

/**
 * Copy up to @p cap counters into @p out (indexed by BIMPROJ_LOCAL_MAP_STAT_*); @p count
 * (may be NULL) receives BIMPROJ_LOCAL_MAP_STAT_COUNT of this library.
 */
BIMPROJ_API bimproj_status bimproj_local_map_stats(const bimproj_local_map* map, uint64_t* out, size_t cap,
                                                   size_t* count);

/**
 * Latest robot pose in the map frame (the newest odometry pose with the ICP correction
 * applied). ::BIMPROJ_E_STATE before the first pose.
 */
BIMPROJ_API bimproj_status bimproj_local_map_pose(const bimproj_local_map* map, double T_map_base[16]);

/** The ICP correction (identity without ICP): corrected T_map_base = correction * odometry. */
BIMPROJ_API bimproj_status bimproj_local_map_correction(const bimproj_local_map* map, double T[16]);

/** Drop all points, poses, counters and the ICP correction; settings are kept. */
BIMPROJ_API bimproj_status bimproj_local_map_clear(bimproj_local_map* map);

typedef struct bimproj_plane_set bimproj_plane_set;

/** Orientation of a plane against gravity (the map frame is z-up). Values pinned. */
typedef enum bimproj_plane_orientation {
  BIMPROJ_PLANE_OTHER = 0, /**< tilted */
  BIMPROJ_PLANE_HORIZONTAL = 1,
  BIMPROJ_PLANE_VERTICAL = 2
} bimproj_plane_orientation;

/** Opening types of a wall plane; a plane's opening mask has bit (1 << type) set. Pinned. */
typedef enum bimproj_opening {
  BIMPROJ_OPENING_DOOR = 1,  /**< a void reaching the floor */
  BIMPROJ_OPENING_WINDOW = 2 /**< a void above the floor */
} bimproj_opening;

/** Create an empty plane set. @param[out] out free with bimproj_plane_set_free. */
BIMPROJ_API bimproj_status bimproj_plane_set_new(bimproj_plane_set** out);
BIMPROJ_API void bimproj_plane_set_free(bimproj_plane_set* set);
BIMPROJ_API const char* bimproj_plane_set_last_error(const bimproj_plane_set* set);

/**
 * Segmentation settings by name (default, unit): voxel_size (0.1 m, normal field) ·
 * distance_threshold (0.06 m inlier gate) · normal_angle (0.2 rad, region growing) ·
 * max_curvature (0.08) · min_inliers (150) · min_area (0.3 m^2) · cluster_tolerance (0.2 m gap
 * that splits coplanar regions) · ransac_iterations (64) · seed (1) · max_planes (500) ·
 * vertical_tolerance (0.1745 rad) · floor_band (0.3 m) · opening_cell (0.1 m) ·
 * door_min_width / door_max_width (0.6 / 2.5 m) · door_min_height / door_max_height (1.6 / 3.2 m) ·
 * door_floor_tolerance (0.2 m) · window_min_width / window_max_width (0.3 / 6 m) ·
 * window_min_height / window_max_height (0.3 / 3 m) · window_min_sill (0.2 m).
 */
BIMPROJ_API bimproj_status bimproj_plane_set_set_param(bimproj_plane_set* set, const char* name, double value);
BIMPROJ_API bimproj_status bimproj_plane_set_get_param(const bimproj_plane_set* set, const char* name, double* value);

/**
 * Replace the set by the planes segmented from @p n points (3n floats, map frame [m]).
 * @p view_dirs (3n floats of point-to-sensor directions, may be NULL) orients the normals
 * towards the sensor; without it they face the centroid of the cloud. NaN/Inf points are
 * skipped. @p n == 0 ::BIMPROJ_E_INVALID_ARGUMENT; all points NaN/Inf ::BIMPROJ_E_NOT_FINITE;
 * on failure the set is unchanged. Finding no plane is not an error (count 0).
 */
BIMPROJ_API bimproj_status bimproj_plane_set_segment(bimproj_plane_set* set, const float* points,
                                                     const float* view_dirs, size_t n);

/** bimproj_plane_set_segment on a local map's points and view directions. */
BIMPROJ_API bimproj_status bimproj_plane_set_segment_local_map(bimproj_plane_set* set, const bimproj_local_map* map);

/**
 * Append a plane given by hand (e.g. replayed or from another segmenter).
 * @param centroid map [m]; @param normal non-zero (normalised here), facing the observed side
 * @param label ::bimproj_label (WALL, FLOOR, CEILING or OTHER are what alignment uses)
 * @param hull 3 * @p num_hull doubles, the extent polygon (>= 3 vertices, within 0.05 m of the plane)
 * @param opening_mask bits (1 << ::bimproj_opening)
 * @param[out] index the new plane's index (may be NULL)
 */
BIMPROJ_API bimproj_status bimproj_plane_set_add(bimproj_plane_set* set, const double centroid[3],
                                                 const double normal[3], int label, const double* hull, size_t num_hull,
                                                 uint32_t opening_mask, size_t* index);

BIMPROJ_API bimproj_status bimproj_plane_set_count(const bimproj_plane_set* set, size_t* count);

/**
 * Read plane @p i (every output may be NULL): centroid [m], unit normal, offset [m]
 * (normal . p = offset), ::bimproj_plane_orientation, ::bimproj_label, inlier count, fit RMS [m],
 * extent area [m^2], opening mask.
 */
BIMPROJ_API bimproj_status bimproj_plane_set_get(const bimproj_plane_set* set, size_t i, double centroid[3],
                                                 double normal[3], double* offset, int* orientation, int* label,
                                                 size_t* num_inliers, double* rms, double* area,
                                                 uint32_t* opening_mask);

/** Borrow plane @p i's extent polygon (convex hull, map [m], CCW about the normal). */
BIMPROJ_API bimproj_status bimproj_plane_set_hull(const bimproj_plane_set* set, size_t i, const double** vertices,
                                                  size_t* num_vertices);

/**
 * Borrow plane @p i's inlier indices into the points of the last segmentation (NULL and 0
 * for planes added by hand).
 */
BIMPROJ_API bimproj_status bimproj_plane_set_inliers(const bimproj_plane_set* set, size_t i, const uint32_t** indices,
                                                     size_t* n);

BIMPROJ_API bimproj_status bimproj_plane_set_opening_count(const bimproj_plane_set* set, size_t i, size_t* count);

/**
 * Opening @p k of plane @p i: its ::bimproj_opening type, the lower-left and upper-right
 * corners of its box in the map frame [m], width, height [m] and sill above the floor [m]
 * (every output may be NULL).
 */
BIMPROJ_API bimproj_status bimproj_plane_set_opening_get(const bimproj_plane_set* set, size_t i, size_t k, int* type,
                                                         double corner_min[3], double corner_max[3], double* width,
                                                         double* height, double* sill);

BIMPROJ_API bimproj_status bimproj_plane_set_clear(bimproj_plane_set* set);

typedef struct bimproj_alignment bimproj_alignment;

/** Verdicts of an alignment run. Values pinned. */
typedef enum bimproj_alignment_outcome {
  BIMPROJ_ALIGN_OK = 0,          /**< T_bim_map is trustworthy */
  BIMPROJ_ALIGN_AMBIGUOUS = 1,   /**< runner-up not ruled out (symmetric room, openings unseen): not aligned */
  BIMPROJ_ALIGN_REFUSED = 2,     /**< score, matched-wall ratio or verified support too low (another building?) */
  BIMPROJ_ALIGN_INSUFFICIENT = 3 /**< too few planes to try (one wall, no floor, ...) */
} bimproj_alignment_outcome;

BIMPROJ_API bimproj_status bimproj_alignment_new(bimproj_alignment** out);
BIMPROJ_API void bimproj_alignment_free(bimproj_alignment* al);
BIMPROJ_API const char* bimproj_alignment_last_error(const bimproj_alignment* al);

/**
 * Alignment settings by name (default, unit): min_cos (0.98, eq. 4) · max_distance (0.2 m) ·
 * lambda (0.6, eq. 5) · min_pair_angle (0.5236 rad) · extent_tolerance (0.5 m) · min_overlap (0.5) ·
 * max_pair_planes (12) · max_hypotheses (24) · ambiguity_margin (1.0 score) · min_score (3.0) ·
 * min_match_ratio (0.6 of the walls) · distinct_yaw (0.0873 rad) · distinct_translation (0.5 m) ·
 * refine_iterations (10) · refine_robust_scale (0.02 m; Cauchy weight per matched plane in the
 * last refinement round, 0 = plain least squares) · vertical_tolerance (0.1745 rad) · door_floor_tolerance (0.2 m) ·
 * verify (1; 0 = decide on S and ambiguity_margin alone, as the paper) · verify_distance (0.06 m) ·
 * verify_edge (0.1 m) · verify_cell (0.2 m) · verify_max_samples (1500 per plane) ·
 * verify_angle (0.0524 rad) · verify_coarse_samples (64 per plane, first pass) · verify_full (6 hypotheses
 * verified with every sample) · semantic_area (1.5 m^2) ·
 * min_support (0.75; replaces min_match_ratio) · ambiguity_area (0.5 m^2) · ambiguity_ratio (0.005) ·
 * zone_floor_tolerance (0.5 m) · zone_max_base_height (2.5 m) (bimproj_alignment_zone_add).
 * Verification: each hypothesis moves the map planes' observed area (the occupied cells of
 * their inliers; a hand-added plane's hull, filled) into bim; area within verify_distance of
 * a site-map surface of compatible normal (cos >= min_cos) and inside its polygon (holes
 * excluded, verify_edge slack) supports it, the rest contradicts it. The best hypothesis is
 * the one with the most support; it is refused below min_support of the observed area, and
 * ambiguous unless the runner-up is contradicted by at least max(ambiguity_area,
 * ambiguity_ratio x the observed area) more than the best.
 */
BIMPROJ_API bimproj_status bimproj_alignment_set_param(bimproj_alignment* al, const char* name, double value);
BIMPROJ_API bimproj_status bimproj_alignment_get_param(const bimproj_alignment* al, const char* name, double* value);

/**
 * Align @p planes (map frame) to the surfaces of @p site (bim frame): vertical offset from
 * floor/ceiling pairs, yaw and in-plane translation by RANSAC over pairs of non-parallel walls,
 * scored S = N_geom + lambda N_sem, refined by least squares over all matched pairs, then (verify = 1)
 * decided on verified area evidence (see bimproj_alignment_set_param); S stays the reported score.
 * Returns ::BIMPROJ_OK when the run completed; its verdict goes to @p outcome (may be NULL)
 * and bimproj_alignment_verdict. Only ::BIMPROJ_ALIGN_OK makes bimproj_alignment_transform succeed.
 */
BIMPROJ_API bimproj_status bimproj_alignment_run(bimproj_alignment* al, const bimproj_plane_set* planes,
                                                 const bimproj_site_map* site, int* outcome);

/** Kinds of bimproj_alignment_zone_add regions. Values pinned. */
typedef enum bimproj_zone_kind {
  BIMPROJ_ZONE_WORK = 0, /**< the plan's work zone: the robot is assumed to start inside one of these */
  BIMPROJ_ZONE_HINT = 1  /**< an operator's hint: the robot is inside one of these too */
} bimproj_zone_kind;

/**
 * Work-zone prior (DESIGN.md §4.3 "Work zone"). A hypothesis whose robot position — @p robot_map
 * of bimproj_alignment_set_robot moved into bim by its T_bim_map — is outside the zone is
 * discarded before the best and the runner-up are chosen, so a copy of the room elsewhere in the
 * building (another unit, another storey) no longer makes the work zone ambiguous. A region is
 * a simple polygon in bim xy (@p xy: @p n >= 3 x y pairs, either orientation, already grown by
 * any margin) on the floor at @p floor_z [m, bim] (NaN: any floor). The robot is on a region's
 * floor when the map's floor plane under it lands within the setting zone_floor_tolerance (0.5 m)
 * of floor_z (with no floor plane under the robot: its base lies between floor_z and floor_z +
 * zone_max_base_height, 2.5 m). With no ::BIMPROJ_ZONE_WORK region the whole site is searched
 * (the paper); ::BIMPROJ_ZONE_HINT regions, when given, must hold the robot as well. Regions stay
 * until bimproj_alignment_zone_clear. ::BIMPROJ_E_INVALID_ARGUMENT on non-finite or too few vertices.
 */
BIMPROJ_API bimproj_status bimproj_alignment_zone_add(bimproj_alignment* al, int kind, double floor_z, const double* xy,
                                                      size_t n);
/** Forget every zone and hint region, the yaw hint and the robot position (whole-site search again). */
BIMPROJ_API bimproj_status bimproj_alignment_zone_clear(bimproj_alignment* al);
/**
 * The robot at the attempt, map frame: base position @p robot_map [m] and heading @p yaw_map
 * [rad] (base x axis about z). Needed for any zone region; without it the zone is not applied
 * (bimproj_alignment_run fails with ::BIMPROJ_E_STATE, so a configured zone is never silently off).
 */
BIMPROJ_API bimproj_status bimproj_alignment_set_robot(bimproj_alignment* al, const double robot_map[3],
                                                       double yaw_map);
/** An operator's heading hint: the robot's yaw in bim within @p tolerance [rad] of @p yaw. */
BIMPROJ_API bimproj_status bimproj_alignment_zone_yaw(bimproj_alignment* al, double yaw, double tolerance);

/** Verdict of the last run and why (borrowed text, "" when aligned). ::BIMPROJ_E_STATE before any run. */
BIMPROJ_API bimproj_status bimproj_alignment_verdict(const bimproj_alignment* al, int* outcome, const char** reason);

/** T_bim_map of the last run; ::BIMPROJ_E_STATE unless its outcome is ::BIMPROJ_ALIGN_OK. */
BIMPROJ_API bimproj_status bimproj_alignment_transform(const bimproj_alignment* al, double T_bim_map[16]);

/**
 * Hypothesis @p rank (0 = best, 1 = runner-up distinct from it) of the last run, whatever the
 * verdict: T_bim_map, score S, N_geom, N_sem (outputs may be NULL). Ranks 2, 3 exist only after an
 * ::BIMPROJ_ALIGN_AMBIGUOUS verdict: further distinct hypotheses the evidence does not rule out
 * either (the rule that kept the runner-up), best first. ::BIMPROJ_E_NOT_FOUND if absent,
 * ::BIMPROJ_E_OUT_OF_RANGE for a negative rank.
 */
BIMPROJ_API bimproj_status bimproj_alignment_hypothesis(const bimproj_alignment* al, int rank, double T_bim_map[16],
                                                        double* score, size_t* n_geom, size_t* n_sem);

/** Number of matched plane pairs of the best hypothesis. */
BIMPROJ_API bimproj_status bimproj_alignment_match_count(const bimproj_alignment* al, size_t* count);

/**
 * Matched pair @p i: plane index in the plane set, surface index in the site map, distance of
 * the aligned map centroid to the BIM plane [m], normal error [rad], semantic agreement (0/1).
 */
BIMPROJ_API bimproj_status bimproj_alignment_match_get(const bimproj_alignment* al, size_t i, size_t* plane_index,
                                                       size_t* surface_index, double* distance, double* angle,
                                                       int* semantic);

/** Indices of bimproj_alignment_metrics' output, the paper's Table 1 (pinned; appended to). */
enum {
  BIMPROJ_METRIC_DETECTED = 0, /**< walls + floors + ceilings in the plane set */
  BIMPROJ_METRIC_MATCHED = 1,
  BIMPROJ_METRIC_RATIO = 2,
  BIMPROJ_METRIC_DISTANCE_MEAN = 3, /**< [m] */
  BIMPROJ_METRIC_DISTANCE_RMSE = 4,
  BIMPROJ_METRIC_DISTANCE_MAX = 5,
  BIMPROJ_METRIC_NORMAL_MEAN = 6, /**< [rad] */
  BIMPROJ_METRIC_NORMAL_RMSE = 7,
  BIMPROJ_METRIC_NORMAL_MAX = 8,
  BIMPROJ_METRIC_HYPOTHESES = 9,         /**< wall-pair hypotheses generated */
  BIMPROJ_METRIC_OBSERVED_AREA = 10,     /**< map wall/floor/ceiling area the verification weighed [m^2] (verify = 1) */
  BIMPROJ_METRIC_SUPPORT = 11,           /**< of it, area on site-map surfaces under the best hypothesis [m^2] */
  BIMPROJ_METRIC_CONFLICT = 12,          /**< area in free space / openings under the best hypothesis [m^2] */
  BIMPROJ_METRIC_RUNNER_UP_SUPPORT = 13, /**< the same for the runner-up [m^2] (0 without one) */
  BIMPROJ_METRIC_RUNNER_UP_CONFLICT = 14,
  BIMPROJ_METRIC_ZONE_DISCARDED = 15, /**< hypotheses discarded for putting the robot outside the zone / hint */
  BIMPROJ_METRIC_COUNT = 16
};

/** Copy up to @p cap metrics of the last run into @p out; @p count (may be NULL) gets BIMPROJ_METRIC_COUNT. */
BIMPROJ_API bimproj_status bimproj_alignment_metrics(const bimproj_alignment* al, double* out, size_t cap,
                                                     size_t* count);

/* ====================================================== re-localisation === */
/*
 * DESIGN.md §4.5, paper §3.2.2: T_bim_base at the stand from a static scan (several sweeps
 * taken while the robot stood still, in the base frame), registered point-to-plane to the
 * site map's surfaces — not to another cloud — from a prior T_bim_base (T_bim_map * T_map_base).
 *
 *   bimproj_relocalizer_new -> _set_param ... -> _set_site_map (builds the nearest-surface
 *   voxel index once per site map) -> _run (any number of times) -> results of the last run.
 *
 * Each run: voxel downsampling per level (coarse to fine), correspondences from the voxel
 * index (candidate surfaces within the level's gate; the nearest plane whose polygon is near
 * wins), Gauss-Newton on a left perturbation in the bim frame with a Geman-McClure kernel whose
 * scale shrinks per level, then the trust checks: inlier ratio, inlier RMS, degeneracy of the
 * 6x6 Gauss-Newton Hessian (scaled so rotations weigh as displacements at the scan's radius),
 * and per-surface residuals (which wall or ceiling disagrees with the BIM, by how much).
 *
 * Covariance order (as ROS's PoseWithCovariance): (x, y, z, rx, ry, rz), an increment in the
 * bim frame applied at the base origin: p' = p + r x (p - t_bim_base) + (x, y, z).
 * One thread: the daemon runs it off its poll loop.
 */

typedef struct bimproj_relocalizer bimproj_relocalizer;

/** Verdicts of a re-localisation run. Values pinned; equal to relocalization_t.OUTCOME_*. */
typedef enum bimproj_reloc_outcome {
  BIMPROJ_RELOC_OK = 0,         /**< every check passed: the pose may drive the projector */
  BIMPROJ_RELOC_DEGENERATE = 1, /**< some direction is not constrained (one wall, a corridor) */
  BIMPROJ_RELOC_POOR_FIT = 2,   /**< inlier ratio, RMS, convergence or prior distance out of limits */
  BIMPROJ_RELOC_NO_DATA = 3     /**< too few usable points, or none near a site-map surface */
} bimproj_reloc_outcome;

/** @return "ok", "degenerate", "poor_fit", "no_data", or NULL outside the enum. Static. */
BIMPROJ_API const char* bimproj_reloc_outcome_str(int outcome);

BIMPROJ_API bimproj_status bimproj_relocalizer_new(bimproj_relocalizer** out);
BIMPROJ_API void bimproj_relocalizer_free(bimproj_relocalizer* rl);
BIMPROJ_API const char* bimproj_relocalizer_last_error(const bimproj_relocalizer* rl);

/**
 * Settings by name (default, unit), set before bimproj_relocalizer_set_site_map for the
 * index ones: cell (0.25 m, index voxel) · max_gate (0.6 m, the widest correspondence gate the
 * index serves) · levels (3) · voxel_coarse (0.3 m) · voxel_fine (0.07 m) · gate_coarse (0.6 m) ·
 * gate_fine (0.06 m) · kernel_coarse (0.15 m) · kernel_fine (0.015 m, Geman-McClure scale) ·
 * iterations (12 per level) · convergence (5e-5 m / rad of the increment) ·
 * min_range (0.5 m) · max_range (40 m) · max_points (60000 after the fine voxel filter) ·
 * inlier_distance (0.045 m) · min_inlier_ratio (0.4) · max_rms (0.03 m) · min_points (200) ·
 * min_constraint (0.02, smallest scaled Hessian eigenvalue per point) · max_prior_translation
 * (1.0 m) · max_prior_rotation (0.35 rad) · surface_gate (0.15 m, per-surface report) ·
 * deviation (0.02 m, a surface whose mean residual exceeds it is flagged) ·
 * deviation_min_points (30) · prior_sigma (0.02 m, 1 sigma of the prior's position: when two
 * poses explain the scan with different surfaces off the BIM and the same number of elements
 * off, the prior decides only within 3 sigma and nearer one of them; otherwise POOR_FIT) ·
 * visibility_margin (0.1 m) · sensor_x, sensor_y, sensor_z (0 m, the LiDAR in the base frame) ·
 * polish_min_scale (0.02 m, smallest biweight scale of the final polish) · polish_points (10000)
 * and polish_share (0.2): the polish runs on that many strided raw points, or that share of the
 * scan if more.
 * Unknown names ::BIMPROJ_E_NOT_FOUND, NaN/Inf ::BIMPROJ_E_NOT_FINITE, out of range
 * ::BIMPROJ_E_OUT_OF_RANGE; nothing is changed then.
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_set_param(bimproj_relocalizer* rl, const char* name, double value);
BIMPROJ_API bimproj_status bimproj_relocalizer_get_param(const bimproj_relocalizer* rl, const char* name,
                                                         double* value);

/**
 * Build the nearest-surface index over @p site's walls, floors, ceilings, slabs, columns,
 * coverings and doors (a closed leaf is what the LiDAR sees in its opening; an open one is
 * clutter the kernel rejects); windows are left out (glass). Surfaces are seen from their
 * normal side only (site-map normals point out of the element), so set sensor_x/y/z to the
 * LiDAR's position in the base frame. The site map is read, not kept: the relocalizer copies
 * what it needs. A site map with none of those surfaces is ::BIMPROJ_E_STATE (and clears
 * any previous index).
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_set_site_map(bimproj_relocalizer* rl, const bimproj_site_map* site);

/**
 * Register @p n points (xyz floats, base frame [m]; non-finite points are skipped) starting
 * from @p T_bim_base_prior. Returns ::BIMPROJ_OK when the run completed, whatever its verdict
 * (written to @p outcome, may be NULL); ::BIMPROJ_E_STATE without a site map. Only
 * ::BIMPROJ_RELOC_OK makes bimproj_relocalizer_transform succeed.
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_run(bimproj_relocalizer* rl, const float* points_base, size_t n,
                                                   const double T_bim_base_prior[16], int* outcome);

/** Verdict of the last run and why (borrowed, "" when ok). ::BIMPROJ_E_STATE before any run. */
BIMPROJ_API bimproj_status bimproj_relocalizer_verdict(const bimproj_relocalizer* rl, int* outcome,
                                                       const char** reason);

/** T_bim_base of the last run; ::BIMPROJ_E_STATE unless its outcome is ::BIMPROJ_RELOC_OK. */
BIMPROJ_API bimproj_status bimproj_relocalizer_transform(const bimproj_relocalizer* rl, double T_bim_base[16]);

/** T_bim_base the last run ended at, whatever the verdict (for reports; never for projection). */
BIMPROJ_API bimproj_status bimproj_relocalizer_estimate(const bimproj_relocalizer* rl, double T_bim_base[16]);

/**
 * 6x6 row-major covariance of the last estimate, order (x, y, z, rx, ry, rz) [m^2, m rad,
 * rad^2], from sigma^2 H^-1 with sigma^2 the weighted residual variance (optimistic: points
 * are treated as independent), and the 6 eigenvalues of the scaled Hessian per inlier in
 * ascending order (may be NULL). Infinite entries where the Hessian is singular.
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_covariance(const bimproj_relocalizer* rl, double cov[36],
                                                          double eigenvalues[6]);

/**
 * Unconstrained directions of the last run (eigenvalue below min_constraint): @p count of
 * them; direction @p i as a unit bim vector and kind 0 = translation along it, 1 = rotation
 * about it (any output may be NULL; i >= count is ::BIMPROJ_E_NOT_FOUND).
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_degenerate_count(const bimproj_relocalizer* rl, size_t* count);
BIMPROJ_API bimproj_status bimproj_relocalizer_degenerate_get(const bimproj_relocalizer* rl, size_t i,
                                                              double direction[3], int* kind);

/** Indices of bimproj_relocalizer_metrics' output (pinned; appended to). */
enum {
  BIMPROJ_RELOC_METRIC_POINTS_IN = 0,    /**< finite points given */
  BIMPROJ_RELOC_METRIC_POINTS_USED = 1,  /**< finite points in range (the fine voxels stand for them) */
  BIMPROJ_RELOC_METRIC_INLIERS = 2,      /**< of those, points whose voxel ends within inlier_distance of its surface */
  BIMPROJ_RELOC_METRIC_INLIER_RATIO = 3, /**< inliers / points used */
  BIMPROJ_RELOC_METRIC_RMS = 4,          /**< point-to-plane RMS of the inliers [m] */
  BIMPROJ_RELOC_METRIC_ITERATIONS = 5,   /**< Gauss-Newton steps over all levels */
  BIMPROJ_RELOC_METRIC_TIME = 6,         /**< compute time of the run [s] */
  BIMPROJ_RELOC_METRIC_PRIOR_TRANSLATION = 7, /**< |t| of estimate vs prior [m] */
  BIMPROJ_RELOC_METRIC_PRIOR_ROTATION = 8,    /**< angle of estimate vs prior [rad] */
  BIMPROJ_RELOC_METRIC_MIN_EIGENVALUE = 9,    /**< smallest scaled Hessian eigenvalue per inlier */
  BIMPROJ_RELOC_METRIC_COUNT = 10
};

/** Copy up to @p cap metrics of the last run into @p out; @p count (may be NULL) gets BIMPROJ_RELOC_METRIC_COUNT. */
BIMPROJ_API bimproj_status bimproj_relocalizer_metrics(const bimproj_relocalizer* rl, double* out, size_t cap,
                                                       size_t* count);

/**
 * Per-surface residuals of the last run, for every site-map surface that at least
 * deviation_min_points points fall within surface_gate of at the estimate: @p count of them;
 * entry @p i: its index in the site map, points, mean signed residual along the surface
 * normal [m] (positive: the as-built surface is on the normal's side of the BIM one), RMS
 * about zero [m], and flagged = 1 when |mean| > deviation. Sorted by |mean|, largest first.
 */
BIMPROJ_API bimproj_status bimproj_relocalizer_surface_count(const bimproj_relocalizer* rl, size_t* count);
BIMPROJ_API bimproj_status bimproj_relocalizer_surface_get(const bimproj_relocalizer* rl, size_t i,
                                                           size_t* surface_index, size_t* points, double* mean,
                                                           double* rms, int* flagged);

/* ========================================================= camera check === */
/*
 * The closed-loop camera check (DESIGN.md §4.6, docs/camera-check.md): after a layout frame is
 * lit, the check camera's image is searched for each outline's light near where the camera
 * should see it, and the light's position is measured ON THE OUTLINE'S SURFACE against the
 * outline, in mm. Pure computation: no I/O, no threads; the daemon feeds it frames.
 *
 *   bimproj_camera_check_new -> _set_param ... -> _set_camera (CAMERA_FRAME's K, distortion,
 *   T_projector_camera) -> _add_outline per plan outline (exactly what the renderer got)
 *   -> _run(image, T_bim_projector the frame was rendered for) -> per outline: _outline_get,
 *   _outline_offset; overall: _refined, _unconstrained_*, _metrics.
 *
 * Each outline is sampled every `sample_step` on its rings (away from corners); each sample is
 * predicted in the image through T_bim_camera = T_bim_projector * T_projector_camera and the
 * camera lens, the lit stripe is found on a profile across the predicted line (OpenCV remap,
 * sub-pixel centroid), and its camera ray meets the outline's plane. Only the distance ACROSS
 * the line is measured (along a line the light cannot be located). Per outline, an offset in
 * the surface plane and a rotation about its normal are fitted to those distances (robust to
 * stray light), and the worst sample's distance is the outline's max error.
 *
 * Refinement: Gauss-Newton over the projector's 6 DoF (translation, rotation about its centre,
 * bim), holding the camera where T_bim_projector * T_projector_camera put it, so that the
 * projector's rays of the rendered frame meet the planes where the camera saw the light.
 * Directions whose 1-sigma at the surfaces exceeds `max_direction_std_mm` are not moved and
 * are reported (bimproj_camera_check_unconstrained_*).
 *
 * What a camera on the projector head can see (docs/camera-check.md): errors between projector
 * and camera (projector lens or mount, renderer, display) in full; an error of the whole head
 * (both together, e.g. a re-localisation error) only as parallax over the camera-projector
 * baseline, i.e. scaled down by about baseline / distance. That one is re-localisation's to catch.
 */

typedef struct bimproj_camera_check bimproj_camera_check;

/** Outcome of one outline. Values pinned. */
typedef enum bimproj_check_outcome {
  BIMPROJ_CHECK_PASSED = 0,     /**< measured; worst point within max_error_mm */
  BIMPROJ_CHECK_FAILED = 1,     /**< measured; worst point beyond max_error_mm: blank it */
  BIMPROJ_CHECK_NOT_FOUND = 2,  /**< in view but its light was not found (or not measurable): no offset */
  BIMPROJ_CHECK_NOT_IN_VIEW = 3 /**< too little of it in the camera image, or its surface faces away: no offset */
} bimproj_check_outcome;

/** @return "passed", "failed", "not_found", "not_in_view", or NULL outside the enum. Static. */
BIMPROJ_API const char* bimproj_check_outcome_str(int outcome);

/** @param[out] out free with bimproj_camera_check_free. */
BIMPROJ_API bimproj_status bimproj_camera_check_new(bimproj_camera_check** out);
/** Free. NULL is a no-op. */
BIMPROJ_API void bimproj_camera_check_free(bimproj_camera_check* cc);
/** @return the last failure's message (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_camera_check_last_error(const bimproj_camera_check* cc);

/**
 * Settings by name (default, unit):
 *  - sample_step (0.01 m), corner_margin (0.01 m: no samples this close to a corner of > 20 deg)
 *  - search_px (12 px: profile half-length across the predicted line; must cover the error)
 *  - min_contrast (20 grey levels of stripe peak above the profile's median)
 *  - min_found_fraction (0.5), min_samples (8), min_in_view (0.5): of an outline's samples
 *  - outlier_mm (1 mm: smallest robust gate on a sample's residual from its outline's fit)
 *  - max_error_mm (2 mm: the verdict)
 *  - refine (1), refine_min_samples (30), iterations (8), max_direction_std_mm (1 mm),
 *    noise_floor_mm (0.1 mm), max_correction_m (0.1 m), max_correction_deg (3 deg)
 * Unknown name: ::BIMPROJ_E_NOT_FOUND; outside its range: ::BIMPROJ_E_OUT_OF_RANGE.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_set_param(bimproj_camera_check* cc, const char* name, double value);
BIMPROJ_API bimproj_status bimproj_camera_check_get_param(const bimproj_camera_check* cc, const char* name,
                                                          double* value);

/**
 * The check camera: image size [px], row-major K[9] (fx, fy > 0, zero skew, last row 0 0 1),
 * OpenCV distortion k1 k2 p1 p2 k3 (NULL = none) and its mount T_projector_camera (as in
 * lcmtypes camera_frame_t). Clears the last results.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_set_camera(bimproj_camera_check* cc, int width, int height,
                                                           const double K[9], const double dist[5],
                                                           const double T_projector_camera[16]);
/** Remove every outline (and the last results). */
BIMPROJ_API bimproj_status bimproj_camera_check_clear_outlines(bimproj_camera_check* cc);
/**
 * Add one outline of item @p item on one base surface, as given to bimproj_renderer_add_outline,
 * with the item's @p guid (copied; may be NULL = ""). Rings of >= 3 vertices; all vertices
 * within 1 mm of one plane. The outline's number among its item's outlines is its order of
 * addition (bimproj_camera_check_outline_get). NULL pointers ::BIMPROJ_E_INVALID_ARGUMENT,
 * NaN ::BIMPROJ_E_NOT_FINITE, no vertices, short rings, off-plane or collinear rings
 * ::BIMPROJ_E_GEOMETRY; on failure nothing is added.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_add_outline(bimproj_camera_check* cc, uint32_t item, const char* guid,
                                                            const double normal[3], const double* vertices,
                                                            size_t num_vertices, const uint32_t* ring_start,
                                                            size_t num_rings);
/**
 * Check one camera image (gray8, @p stride bytes per row, 0 = @p width; top row first) of a
 * frame rendered at @p T_bim_projector. Its size must be the camera's. No camera or no outlines:
 * ::BIMPROJ_E_STATE; NULL or empty image, wrong size: ::BIMPROJ_E_INVALID_ARGUMENT; NaN pose:
 * ::BIMPROJ_E_NOT_FINITE; on failure the previous results stay. @p num_failed (may be NULL):
 * outlines not passed (failed, not found, not in view).
 */
BIMPROJ_API bimproj_status bimproj_camera_check_run(bimproj_camera_check* cc, const uint8_t* gray, int width,
                                                    int height, size_t stride, const double T_bim_projector[16],
                                                    size_t* num_failed);
/** Number of outlines in the last results (one per added outline, in order). */
BIMPROJ_API bimproj_status bimproj_camera_check_count(const bimproj_camera_check* cc, size_t* count);
/**
 * Outline @p i of the last run: its item, number among the item's outlines, ::bimproj_check_outcome,
 * GUID and reason ("" when passed) — both borrowed until the next non-const call. Outputs may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_outline_get(const bimproj_camera_check* cc, size_t i, uint32_t* item,
                                                            size_t* outline, int* outcome, const char** guid,
                                                            const char** reason);
/**
 * What was measured of outline @p i [mm, deg]: the light minus the expected outline along the
 * surface axes (bimproj_camera_check_outline_axes), the rotation about the surface normal
 * (counter-clockwise seen against the normal, i.e. looking at the surface from the room), the
 * worst sample's and the RMS distance across the line. Not measured (not found / not in view):
 * ::BIMPROJ_E_STATE, never an offset. Outputs may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_outline_offset(const bimproj_camera_check* cc, size_t i,
                                                               double offset_mm[2], double* rotation_deg,
                                                               double* max_error_mm, double* rms_mm);
/**
 * The surface axes of outline @p i's offsets (bim, unit): walls u horizontal (z x n), v up;
 * floors and ceilings (|n_z| > 0.9) u along bim x projected, v = n x u.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_outline_axes(const bimproj_camera_check* cc, size_t i, double axis_u[3],
                                                             double axis_v[3]);
/** Samples of outline @p i: on its rings, in the image, with light found, used in its fit. */
BIMPROJ_API bimproj_status bimproj_camera_check_outline_samples(const bimproj_camera_check* cc, size_t i,
                                                                size_t* samples, size_t* in_view, size_t* found,
                                                                size_t* used);
/**
 * The refined T_bim_projector of the last run. @p observable gets 1 when all 6 pose directions
 * were constrained, 0 when some were left as they were (bimproj_camera_check_unconstrained_*);
 * @p reason (borrowed) says why not refined or what was left. Not refined (too few samples,
 * refine = 0, nothing constrained, correction beyond its limits): ::BIMPROJ_E_STATE, and
 * @p observable / @p reason are still written. Outputs may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_refined(const bimproj_camera_check* cc, double T_bim_projector[16],
                                                        int* observable, const char** reason);
/**
 * What the refined pose predicts for outline @p i: the worst and RMS distance across the line of
 * its samples once the projector is where bimproj_camera_check_refined says [mm] (the residuals
 * the refinement leaves; the daemon re-shows a failed item at the refined pose only when this is
 * well within max_error_mm, then checks it again). Not refined, or the outline not measured:
 * ::BIMPROJ_E_STATE. Outputs may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_camera_check_outline_refined(const bimproj_camera_check* cc, size_t i,
                                                                double* max_error_mm, double* rms_mm);
/** Number of pose directions the last run's measurements did not constrain. */
BIMPROJ_API bimproj_status bimproj_camera_check_unconstrained_count(const bimproj_camera_check* cc, size_t* count);
/**
 * Unconstrained direction @p i: @p twist = (tx, ty, tz [m], rx, ry, rz [rad]) in bim about the
 * projector centre, a unit vector once rotation is scaled by the lever arm
 * (::BIMPROJ_CHECK_METRIC_LEVER_ARM); @p std_mm its 1-sigma at the surfaces [mm].
 */
BIMPROJ_API bimproj_status bimproj_camera_check_unconstrained_get(const bimproj_camera_check* cc, size_t i,
                                                                  double twist[6], double* std_mm);

/** Indices of bimproj_camera_check_metrics' output (pinned; appended to). */
enum {
  BIMPROJ_CHECK_METRIC_PASSED = 0,         /**< outlines passed */
  BIMPROJ_CHECK_METRIC_FAILED = 1,         /**< outlines measured beyond max_error_mm */
  BIMPROJ_CHECK_METRIC_NOT_FOUND = 2,      /**< outlines not found or not in view */
  BIMPROJ_CHECK_METRIC_WORST_ERROR = 3,    /**< worst max error of the measured outlines [mm] */
  BIMPROJ_CHECK_METRIC_RMS_BEFORE = 4,     /**< RMS across-line residual of the refinement's samples before [mm] */
  BIMPROJ_CHECK_METRIC_RMS_AFTER = 5,      /**< ... and after refining [mm] */
  BIMPROJ_CHECK_METRIC_CORRECTION_M = 6,   /**< refined minus given projector position [m] */
  BIMPROJ_CHECK_METRIC_CORRECTION_DEG = 7, /**< refined minus given projector rotation [deg] */
  BIMPROJ_CHECK_METRIC_SAMPLES_USED = 8,   /**< samples the refinement used */
  BIMPROJ_CHECK_METRIC_LEVER_ARM = 9,      /**< RMS projector-to-sample distance [m] */
  BIMPROJ_CHECK_METRIC_TIME = 10,          /**< compute time of the run [s] */
  BIMPROJ_CHECK_METRIC_WORST_AFTER =
      11, /**< worst residual of the refinement's samples after refining [mm]; 0 if not refined */
  BIMPROJ_CHECK_METRIC_COUNT = 12
};

/** Copy up to @p cap metrics of the last run into @p out; @p count (may be NULL) gets BIMPROJ_CHECK_METRIC_COUNT. */
BIMPROJ_API bimproj_status bimproj_camera_check_metrics(const bimproj_camera_check* cc, double* out, size_t cap,
                                                        size_t* count);

/* ============================================================ simulation === */
/*
 * Ray casting on a BVH over triangles (also for the planner's line-of-sight checks), the
 * spinning LiDAR, drifting odometry and the projector-light camera model of the simulator.
 */

/** Triangle / element index meaning "none" (no element set, or the ray hit nothing). */
#define BIMPROJ_NO_ELEMENT 0xFFFFFFFFu

typedef struct bimproj_raycaster bimproj_raycaster;

/**
 * Build a ray caster (binned-SAH BVH, double precision) over a triangle mesh (copied).
 * @param vertices 3 * @p num_vertices doubles [m], any frame ("world" below)
 * @param triangles 3 * @p num_triangles vertex indices (< num_vertices)
 * @param triangle_element per-triangle element index reported with hits, or NULL
 * @param[out] out the new handle; free with bimproj_raycaster_free. NULL on failure.
 * No triangles is ::BIMPROJ_E_INVALID_ARGUMENT, a bad index ::BIMPROJ_E_OUT_OF_RANGE, a
 * non-finite vertex ::BIMPROJ_E_NOT_FINITE, only zero-area triangles ::BIMPROJ_E_GEOMETRY.
 * Zero-area triangles are never hit.
 */
BIMPROJ_API bimproj_status bimproj_raycaster_new(const double* vertices, size_t num_vertices, const uint32_t* triangles,
                                                 size_t num_triangles, const uint32_t* triangle_element,
                                                 bimproj_raycaster** out);

/**
 * Build a ray caster over the mesh of a site map (bim frame); hits report the site map's
 * element indices (bimproj_site_map_element_guid). An empty mesh is ::BIMPROJ_E_STATE
 * (the site map handle's last error is not touched; the mesh is copied).
 */
BIMPROJ_API bimproj_status bimproj_raycaster_new_from_site_map(const bimproj_site_map* map, bimproj_raycaster** out);

/** Free a ray caster. NULL is a no-op. */
BIMPROJ_API void bimproj_raycaster_free(bimproj_raycaster* rc);

/** @return the last error message of @p rc (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_raycaster_last_error(const bimproj_raycaster* rc);

/** Tree statistics: triangles kept (non-degenerate), nodes, depth. Any output may be NULL. */
BIMPROJ_API bimproj_status bimproj_raycaster_stats(const bimproj_raycaster* rc, size_t* num_triangles,
                                                   size_t* num_nodes, size_t* depth);

/**
 * 1 = answer every cast by testing every triangle (the slow reference the tests and the
 * benchmark compare the BVH with); 0 = use the BVH (default).
 */
BIMPROJ_API bimproj_status bimproj_raycaster_set_brute_force(bimproj_raycaster* rc, int on);

/**
 * First hits of @p n rays from one origin.
 * @param origin ray origin, world [m]
 * @param directions 3n doubles; need not be unit (normalised inside), must be non-zero
 * @param t_min, t_max hits with t_min < t < t_max count (t_max may be INFINITY) [m]
 * @param[out] t distance along the unit direction [m], INFINITY when nothing is hit (required)
 * @param[out] triangle hit triangle index or ::BIMPROJ_NO_ELEMENT (may be NULL)
 * @param[out] element its element index or ::BIMPROJ_NO_ELEMENT (may be NULL)
 * @param[out] normal 3n doubles, unit geometric normal facing the ray origin, 0 on a miss (may be NULL)
 * A zero direction is ::BIMPROJ_E_INVALID_ARGUMENT, a non-finite input ::BIMPROJ_E_NOT_FINITE,
 * t_min < 0 or t_max <= t_min ::BIMPROJ_E_OUT_OF_RANGE; then nothing is written.
 */
BIMPROJ_API bimproj_status bimproj_raycaster_cast(bimproj_raycaster* rc, const double origin[3],
                                                  const double* directions, size_t n, double t_min, double t_max,
                                                  double* t, uint32_t* triangle, uint32_t* element, double* normal);

/** bimproj_raycaster_cast with float32 directions (3n floats). */
BIMPROJ_API bimproj_status bimproj_raycaster_cast_f(bimproj_raycaster* rc, const double origin[3],
                                                    const float* directions, size_t n, double t_min, double t_max,
                                                    double* t, uint32_t* triangle, uint32_t* element, double* normal);

/**
 * Line of sight for @p n segments: blocked[i] = 1 when a triangle lies strictly between
 * from[i] and to[i], shortened by @p end_tol [m] at the far end (so a target on a surface
 * does not block itself). Segments shorter than end_tol are clear.
 */
BIMPROJ_API bimproj_status bimproj_raycaster_segments_blocked(bimproj_raycaster* rc, const double* from,
                                                              const double* to, size_t n, double end_tol,
                                                              uint8_t* blocked);

typedef struct bimproj_lidar bimproj_lidar;

/**
 * A spinning LiDAR from the built-in table ("os1-32", "os1-64", "os1-128"; mirrored in
 * config/lidar/): 45 deg vertical FOV, uniform beams, 1024 columns at 10 Hz, range
 * 0.3..120 m, range noise sigma 0.015 m, no dropouts. Unknown name: ::BIMPROJ_E_NOT_FOUND.
 * Sensor frame x forward, y left, z up; column c fires at azimuth -2 pi c / columns (clockwise
 * seen from above) and at c / (columns * rate) s after the sweep start.
 * @param[out] out free with bimproj_lidar_free.
 */
BIMPROJ_API bimproj_status bimproj_lidar_new(const char* profile, bimproj_lidar** out);
/** Free a LiDAR. NULL is a no-op. */
BIMPROJ_API void bimproj_lidar_free(bimproj_lidar* lidar);
/** @return the last error message (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_lidar_last_error(const bimproj_lidar* lidar);
/** Columns per revolution [16, 16384] and revolutions per second (0, 100] [Hz]. */
BIMPROJ_API bimproj_status bimproj_lidar_set_mode(bimproj_lidar* lidar, int columns, double rate_hz);
/** Replace the beams: @p n elevations [rad], strictly increasing (beam 0 lowest), within +-pi/2. */
BIMPROJ_API bimproj_status bimproj_lidar_set_beams(bimproj_lidar* lidar, const double* elevation_rad, size_t n);
/** Returns closer than @p range_min or farther than @p range_max are not reported [m]. */
BIMPROJ_API bimproj_status bimproj_lidar_set_range_limits(bimproj_lidar* lidar, double range_min, double range_max);
/** Gaussian range noise, 1 sigma [m], >= 0 (NaN/Inf: ::BIMPROJ_E_NOT_FINITE; any bad setting changes nothing). */
BIMPROJ_API bimproj_status bimproj_lidar_set_range_noise(bimproj_lidar* lidar, double sigma_m);
/** Probability in [0, 1] that a valid return is lost. */
BIMPROJ_API bimproj_status bimproj_lidar_set_dropout(bimproj_lidar* lidar, double probability);
/** Beams, columns, rate [Hz] and the most points a sweep can return (beams * columns). Outputs may be NULL. */
BIMPROJ_API bimproj_status bimproj_lidar_info(const bimproj_lidar* lidar, size_t* num_beams, int* columns,
                                              double* rate_hz, size_t* max_points);
/** Copy the beam elevations [rad] into @p out (capacity @p cap; too small: ::BIMPROJ_E_BUFFER_TOO_SMALL). */
BIMPROJ_API bimproj_status bimproj_lidar_beam_elevations(const bimproj_lidar* lidar, double* out, size_t cap);

/**
 * Simulate one sweep against @p rc. The sensor moves at constant velocity from
 * @p T_world_lidar_start (sweep start) to @p T_world_lidar_end (one period later); each point is
 * given in the sensor frame at its own firing time. Deterministic for @p seed.
 * Outputs are caller buffers of capacity @p cap points (>= max_points of bimproj_lidar_info,
 * else ::BIMPROJ_E_BUFFER_TOO_SMALL); only @p points_lidar is required, the others may be NULL.
 * @param[out] points_lidar 3 * cap floats, xyz [m]
 * @param[out] ring beam index per point
 * @param[out] time_offset_us firing time minus sweep start [us]
 * @param[out] range measured range [m]
 * @param[out] intensity |cos incidence| * 100
 * @param[out] element truth: element index of the surface hit
 * @param[out] num_points valid returns written
 */
BIMPROJ_API bimproj_status bimproj_lidar_scan(bimproj_lidar* lidar, const bimproj_raycaster* rc,
                                              const double T_world_lidar_start[16], const double T_world_lidar_end[16],
                                              uint64_t seed, float* points_lidar, int16_t* ring,
                                              int32_t* time_offset_us, float* range, float* intensity,
                                              uint32_t* element, size_t cap, size_t* num_points);

typedef struct bimproj_odometry bimproj_odometry;

/**
 * Drifting odometry starting at @p T_map_base0. Each update integrates the true body motion
 * with its distance scaled by (1 + scale_error) and yaw_drift_per_m [rad/m] of heading error
 * added per metre. |scale_error| < 0.5, |yaw_drift_per_m| < 0.5 (else ::BIMPROJ_E_OUT_OF_RANGE).
 * @param[out] out free with bimproj_odometry_free.
 */
BIMPROJ_API bimproj_status bimproj_odometry_new(const double T_map_base0[16], double scale_error,
                                                double yaw_drift_per_m, bimproj_odometry** out);
/** Free. NULL is a no-op. */
BIMPROJ_API void bimproj_odometry_free(bimproj_odometry* odo);
/** @return the last error message (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_odometry_last_error(const bimproj_odometry* odo);
/**
 * Integrate the true motion from @p T_world_base_prev to @p T_world_base_cur (any world frame);
 * writes the new estimate T_map_base and (may be NULL) the true distance travelled so far [m].
 */
BIMPROJ_API bimproj_status bimproj_odometry_update(bimproj_odometry* odo, const double T_world_base_prev[16],
                                                   const double T_world_base_cur[16], double T_map_base[16],
                                                   double* distance_m);

typedef struct bimproj_light bimproj_light;

/**
 * The projector-light camera model: set the projector (true intrinsics) and the camera, then
 * render. Defaults: supersample 3 (3x3 rays per pixel), ambient 0.05, shadows on.
 * @param[out] out free with bimproj_light_free.
 */
BIMPROJ_API bimproj_status bimproj_light_new(bimproj_light** out);
/** Free. NULL is a no-op. */
BIMPROJ_API void bimproj_light_free(bimproj_light* light);
/** @return the last error message (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_light_last_error(const bimproj_light* light);
/** Projector image size [px], row-major K[9] [px] and OpenCV distortion k1 k2 p1 p2 k3 (may be NULL = none). */
BIMPROJ_API bimproj_status bimproj_light_set_projector(bimproj_light* light, int width, int height, const double K[9],
                                                       const double distortion[5]);
/** Camera size [px], row-major K[9] and its mount T_projector_camera; an ideal pinhole until
 *  bimproj_light_set_camera_distortion (this call resets the camera's distortion to none). */
BIMPROJ_API bimproj_status bimproj_light_set_camera(bimproj_light* light, int width, int height, const double K[9],
                                                    const double T_projector_camera[16]);
/**
 * The camera's lens: OpenCV distortion k1 k2 p1 p2 k3 (NULL = none), so the image is as distorted
 * as the real camera's. Camera not set: ::BIMPROJ_E_STATE. NaN/Inf: ::BIMPROJ_E_NOT_FINITE. A model
 * without a unique ray at some pixel corner of the image border (it folds over):
 * ::BIMPROJ_E_INVALID_ARGUMENT. On error the camera is unchanged.
 */
BIMPROJ_API bimproj_status bimproj_light_set_camera_distortion(bimproj_light* light, const double distortion[5]);
/** @p n x @p n rays per camera pixel, n in [1, 16]. */
BIMPROJ_API bimproj_status bimproj_light_set_supersample(bimproj_light* light, int n);
/** Camera value of unlit surfaces, in [0, 1]. */
BIMPROJ_API bimproj_status bimproj_light_set_ambient(bimproj_light* light, double ambient);
/** 1 = points hidden from the projector stay dark (default), 0 = no shadow rays. */
BIMPROJ_API bimproj_status bimproj_light_set_shadows(bimproj_light* light, int on);
/**
 * Render what the camera sees with the projector at its TRUE pose @p T_world_projector.
 * @param projector_image gray8, width*height bytes of the projector set before (@p num_bytes must match)
 * @param[out] image camera width*height floats in [0, 1] (required)
 * @param[out] hit_points width*height*3 doubles, world hit at each pixel centre, NaN if none (may be NULL)
 * @param[out] elements width*height element indices at pixel centres (may be NULL)
 * @param[out] projector_uv width*height*2 projector pixel lighting each pixel centre, NaN if none (may be NULL)
 * Projector or camera not set: ::BIMPROJ_E_STATE.
 */
BIMPROJ_API bimproj_status bimproj_light_render(bimproj_light* light, const bimproj_raycaster* rc,
                                                const double T_world_projector[16], const uint8_t* projector_image,
                                                size_t num_bytes, float* image, double* hit_points, uint32_t* elements,
                                                double* projector_uv);

/* ================================================================= renderer === */
/*
 * The layout renderer (DESIGN.md §4.6): draws the plan's outlines (with holes), centre
 * crosses, labels and element ids, all given in the bim frame, as the projector sees them
 * from T_bim_projector, into a gray8 image of exactly the projector's resolution.
 *  - OpenGL ES 3 through EGL, offscreen: its own surfaceless Mesa display, or a display the
 *    caller already initialised (the daemon's KMS/GBM one).
 *  - Projector model: OpenCV pinhole K and distortion k1 k2 p1 p2 k3. Distortion is
 *    pre-applied: image pixel (u, v) shows what lies along the ray of the distorted model,
 *    i.e. a bim point X lands on the pixel cv::projectPoints(X, rvec, tvec, K, dist) gives,
 *    so straight lines on the wall stay straight. (An ideal pinhole image with a margin is
 *    rendered first, then warped through a 16 px mesh whose nodes carry their exact rays,
 *    computed once per profile; docs/render.md.)
 *  - Lines have a constant width ON THE SURFACE (default 3 mm): each segment is a quad in
 *    its base plane; for the depth test it counts as 2 mm in front of its surface. Only
 *    where that would be under 1 px across is it widened to 1 px (set_min_line_px).
 *  - The site mesh is a depth-only occluder: a mark hidden from the projector by another
 *    wall (around a corner) is not drawn. Marks on surfaces facing away are not drawn.
 *  - Rows are returned top row first, row-major (the OpenCV image convention).
 * A renderer's EGL context is made current only inside its own calls; a context the caller
 * had current on the thread is restored before returning.
 */

typedef struct bimproj_renderer bimproj_renderer;

/** Mark kinds; values pinned, equal to lcmtypes mark_t.KIND_*. */
typedef enum bimproj_mark_kind {
  BIMPROJ_MARK_CROSS = 1,     /**< two strokes of length `size` through `position`, along direction and up */
  BIMPROJ_MARK_LABEL = 2,     /**< `text` of height `size`, centred on `position`, standing on it (above) */
  BIMPROJ_MARK_ELEMENT_ID = 3 /**< `text` of height `size`, centred on `position`, hanging from it (below) */
} bimproj_mark_kind;

/**
 * A new, closed renderer (no EGL yet: this cannot fail for lack of a GPU).
 * @param[out] out free with bimproj_renderer_free.
 */
BIMPROJ_API bimproj_status bimproj_renderer_new(bimproj_renderer** out);
/**
 * Open it on its own surfaceless EGL display (EGL_PLATFORM_SURFACELESS_MESA) for a projector.
 * @param width, height projector image [px], each in [1, 8192]
 * @param K row-major 3x3 [px]: fx, fy > 0, zero skew, last row 0 0 1
 * @param dist OpenCV k1 k2 p1 p2 k3, or NULL for none
 * EGL/GLES 3 not available: ::BIMPROJ_E_UNSUPPORTED (the message names the step that failed);
 * already open: ::BIMPROJ_E_STATE. Every call below except _free, _last_error and _stats
 * needs an open renderer (else ::BIMPROJ_E_STATE).
 */
BIMPROJ_API bimproj_status bimproj_renderer_open(bimproj_renderer* r, int width, int height, const double K[9],
                                                 const double dist[5]);
/**
 * The same on an EGLDisplay the caller initialised (passed as void*, e.g. a GBM display);
 * the renderer makes its own context on it and never terminates the display.
 */
BIMPROJ_API bimproj_status bimproj_renderer_open_on_display(bimproj_renderer* r, void* egl_display, int width,
                                                            int height, const double K[9], const double dist[5]);
/** Free (GL objects, EGL context). NULL is a no-op. */
BIMPROJ_API void bimproj_renderer_free(bimproj_renderer* r);
/** @return the last error message (borrowed; "" if none). */
BIMPROJ_API const char* bimproj_renderer_last_error(const bimproj_renderer* r);
/**
 * Image size, the render target size [px] (the output's; the larger ideal image's on the
 * remap fallback for a lens that folds inside the image) and the GL renderer string
 * (borrowed, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"). Outputs may be NULL.
 */
BIMPROJ_API bimproj_status bimproj_renderer_info(const bimproj_renderer* r, int* width, int* height, int* render_width,
                                                 int* render_height, const char** gl_renderer);
/** Line width on the surface [mm], in (0, 1000]; outlines and crosses. Default 3 mm. */
BIMPROJ_API bimproj_status bimproj_renderer_set_line_width_mm(bimproj_renderer* r, double mm);
/**
 * Lines (outlines, crosses, glyph strokes) are widened to at least @p px pixels across where
 * their width on the surface would come out thinner (far throws): a sub-pixel line breaks
 * into dashes. In [0, 16]; 0 = exact surface width always. Default 1.
 */
BIMPROJ_API bimproj_status bimproj_renderer_set_min_line_px(bimproj_renderer* r, double px);
/** Gray levels of the background and of the layout, 0..255 (the profile's brightness limits). Default 0, 255. */
BIMPROJ_API bimproj_status bimproj_renderer_set_brightness(bimproj_renderer* r, int background, int foreground);
/**
 * Occluder mesh (copied): vertices 3 * @p num_vertices doubles (bim [m]), triangles 3 * @p num_triangles
 * indices. Depth only: never drawn itself. 0 triangles removes it.
 */
BIMPROJ_API bimproj_status bimproj_renderer_set_occluder(bimproj_renderer* r, const double* vertices,
                                                         size_t num_vertices, const uint32_t* triangles,
                                                         size_t num_triangles);
/** The site map's triangle mesh as the occluder (an empty mesh is ::BIMPROJ_E_STATE). */
BIMPROJ_API bimproj_status bimproj_renderer_set_site_mesh(bimproj_renderer* r, const bimproj_site_map* map);
/** Remove every outline and mark. */
BIMPROJ_API bimproj_status bimproj_renderer_clear_items(bimproj_renderer* r);
/**
 * Add one outline of item @p item (any caller id, e.g. the plan item index) on a base surface.
 * @param normal base plane normal, bim, pointing into the room (normalised here)
 * @param vertices 3 * @p num_vertices doubles, closed rings concatenated (last vertex not repeated), bim [m]
 * @param ring_start @p num_rings first-vertex indices, strictly increasing, ring_start[0] = 0,
 *        every ring >= 2 vertices; NULL with num_rings 0 means one ring of all vertices
 */
BIMPROJ_API bimproj_status bimproj_renderer_add_outline(bimproj_renderer* r, uint32_t item, const double normal[3],
                                                        const double* vertices, size_t num_vertices,
                                                        const uint32_t* ring_start, size_t num_rings);
/**
 * Add a mark (::bimproj_mark_kind) of item @p item: @p position on the surface, unit in-plane
 * @p direction (text baseline / first stroke), surface @p normal; "up" is normal x direction.
 * @p size stroke length or text height [m] (> 0). @p text: printable ASCII for labels and ids
 * (letters, digits, _ $ - . : / + = ( ) ,; others draw as a box), ignored for crosses.
 */
BIMPROJ_API bimproj_status bimproj_renderer_add_mark(bimproj_renderer* r, uint32_t item, int kind,
                                                     const double position[3], const double direction[3],
                                                     const double normal[3], double size, const char* text);
/** Show (1) or hide (0) every outline and mark of @p item (unknown item: ::BIMPROJ_E_NOT_FOUND). */
BIMPROJ_API bimproj_status bimproj_renderer_set_item_visible(bimproj_renderer* r, uint32_t item, int visible);
/** Number of items and of line quads currently held (outputs may be NULL). */
BIMPROJ_API bimproj_status bimproj_renderer_stats(const bimproj_renderer* r, size_t* num_items, size_t* num_quads);
/** Render one frame from the projector pose @p T_bim_projector (rigid, tolerance 1e-6). */
BIMPROJ_API bimproj_status bimproj_renderer_render(bimproj_renderer* r, const double T_bim_projector[16]);
/**
 * Copy the last rendered frame, gray8, width*height bytes, top row first.
 * @p cap smaller than width*height: ::BIMPROJ_E_BUFFER_TOO_SMALL; nothing rendered yet: ::BIMPROJ_E_STATE.
 */
BIMPROJ_API bimproj_status bimproj_renderer_read_gray8(bimproj_renderer* r, uint8_t* out, size_t cap);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* BIMPROJ_BIMPROJ_H */
