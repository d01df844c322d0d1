// SPDX-License-Identifier: Apache-2.0
/* A plain C user of the installed library: built only with `pkg-config --cflags --libs bimproj`. */
#include <bimproj/bimproj.h>
#include <stdio.h>
#include <string.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s SITEMAP_OUT\n", argv[0]);
    return 2;
  }
  if (strcmp(bimproj_version(), BIMPROJ_VERSION_STRING) != 0) {
    fprintf(stderr, "header %s != library %s\n", BIMPROJ_VERSION_STRING, bimproj_version());
    return 1;
  }
  bimproj_site_map* m = NULL;
  if (bimproj_site_map_new(&m) != BIMPROJ_OK) return 1;
  const double wall[] = {0, 0, 0, 0, 5, 0, 0, 5, 3, 0, 0, 3};
  size_t idx;
  bimproj_status s = bimproj_site_map_add_surface(m, "W1", "IfcWall", BIMPROJ_LABEL_WALL, wall, 4, NULL, 0, 1e-6, &idx);
  if (s != BIMPROJ_OK) {
    fprintf(stderr, "add: %s: %s\n", bimproj_status_str(s), bimproj_site_map_last_error(m));
    return 1;
  }
  s = bimproj_site_map_add_surface(m, "", "IfcWall", BIMPROJ_LABEL_WALL, wall, 4, NULL, 0, 1e-6, &idx);
  if (s != BIMPROJ_E_INVALID_ARGUMENT) {
    fprintf(stderr, "empty guid accepted\n");
    return 1;
  }
  s = bimproj_site_map_save(m, argv[1]);
  if (s != BIMPROJ_OK) {
    fprintf(stderr, "save: %s\n", bimproj_site_map_last_error(m));
    return 1;
  }
  char id[17];
  bimproj_site_map_id(m, id, sizeof id);
  printf("bimproj %s site map %s\n", bimproj_version(), id);
  bimproj_site_map_free(m);
  return 0;
}
