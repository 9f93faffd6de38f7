/* A C99 program that knows lol only by its installed header and library (tests/consumer): the
 * library it runs with is the one its header describes, the loss of a square that moves inside
 * its light cone is 0 and outside it is not, and bad input gets a status and a message. */
#include <lol/lol.h>
#include <stdio.h>
#include <string.h>

#define LOL_CONSUMER_STR_(x) #x
#define LOL_CONSUMER_STR(x) LOL_CONSUMER_STR_(x)

enum { B = 2, H = 16, W = 16 };

static void draw_square(float* frame, int top, int left) {
  int i, j;
  for (i = 0; i < H; ++i)
    for (j = 0; j < W; ++j)
      frame[i * W + j] = (i >= top && i < top + 5 && j >= left && j < left + 5) ? 1.0f : -1.0f;
}

int main(void) {
  const char* header_version = LOL_CONSUMER_STR(LOL_VERSION_MAJOR) "." LOL_CONSUMER_STR(
      LOL_VERSION_MINOR) "." LOL_CONSUMER_STR(LOL_VERSION_PATCH);
  static float prev[B * H * W], pred[B * H * W], grad[B * H * W];
  const int32_t radius[B] = {1, 1};
  float loss = -1.0f, emerge[B], vanish[B];
  lol_options options;
  lol_shape shape = {B, 1, H, W, LOL_LAYOUT_NCHW};
  int status;

  if (strcmp(lol_version_string(), header_version) != 0) {
    fprintf(stderr, "library %s, header %s\n", lol_version_string(), header_version);
    return 1;
  }
#ifdef LOL_CONSUMER_PACKAGE_VERSION
  if (strcmp(LOL_CONSUMER_PACKAGE_VERSION, header_version) != 0) {
    fprintf(stderr, "package %s, header %s\n", LOL_CONSUMER_PACKAGE_VERSION, header_version);
    return 1;
  }
#endif

  draw_square(prev, 5, 5);
  draw_square(prev + H * W, 5, 5);
  draw_square(pred, 5, 6);          /* moved by 1: inside the cone of radius 1 */
  draw_square(pred + H * W, 5, 10); /* moved by 5: outside */
  lol_options_default(&options);
  options.reduction = LOL_REDUCTION_SUM;
  options.cone_sharpness = 0.01f; /* the support form: a move inside the cone costs exactly 0 */
  status = lol_loss(&options, &shape, pred, prev, NULL, radius, NULL, &loss, emerge, vanish, grad);
  if (status != LOL_OK) {
    fprintf(stderr, "lol_loss: %s: %s\n", lol_status_string(status), lol_last_error());
    return 1;
  }
  if (!(emerge[0] == 0.0f && vanish[0] == 0.0f && emerge[1] > 0.0f && vanish[1] > 0.0f)) {
    fprintf(stderr, "emerge %g %g, vanish %g %g\n", emerge[0], emerge[1], vanish[0], vanish[1]);
    return 1;
  }

  shape.height = 0;
  status = lol_loss(&options, &shape, pred, prev, NULL, radius, NULL, &loss, NULL, NULL, NULL);
  if (status != LOL_ERR_SHAPE || strlen(lol_last_error()) == 0) {
    fprintf(stderr, "height 0 gave %s: '%s'\n", lol_status_string(status), lol_last_error());
    return 1;
  }
  printf("C consumer: lol %s (%s), L = %g\n", lol_version_string(), lol_simd_target(), loss);
  return 0;
}
