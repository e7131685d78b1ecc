/* Compiled with -std=c99 -Wall -Wextra -pedantic -Werror: the public header must stay C99. */
#include "gridlight/gridlight.h"

int gridlight_header_c99_check(void);
int gridlight_header_c99_check(void) {
  gridlight_pattern_options options = GRIDLIGHT_PATTERN_OPTIONS_INIT;
  gridlight_image_view view = {0, 0, 0, 0, GRIDLIGHT_PIXEL_BGR8, 0.0};
  (void)view;
  return (int)options.struct_size;
}
