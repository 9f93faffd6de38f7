/* A C99 caller of lol: the loss and its gradient for a batch of two 3-channel 16x16 frames in
 * which a square moves by one pixel (inside the light cone, r = 1) and by five (outside it). */
#include <lol/lol.h>
#include <stdio.h>
#include <stdlib.h>

enum { B = 2, C = 3, H = 16, W = 16 };

static void draw_square(float* frame, int top, int left) {
  int c, i, j;
  for (c = 0; c < C; ++c)
    for (i = 0; i < H; ++i)
      for (j = 0; j < W; ++j)
        frame[(c * H + i) * W + j] =
            (i >= top && i < top + 5 && j >= left && j < left + 5) ? 1.0f : -1.0f;
}

int main(void) {
  static float prev[B * C * H * W], pred[B * C * H * W], grad[B * C * H * W];
  const int32_t radius[B] = {1, 1};
  float loss = 0.0f, emerge[B], vanish[B];
  lol_options options;
  lol_shape shape;
  int status, b;

  shape.batch = B;
  shape.channels = C;
  shape.height = H;
  shape.width = W;
  shape.layout = LOL_LAYOUT_NCHW;
  for (b = 0; b < B; ++b)
    draw_square(prev + b * C * H * W, 5, 5);
  draw_square(pred, 5, 6);              /* moved by 1: inside the cone */
  draw_square(pred + C * H * W, 5, 10); /* moved by 5: outside */

  lol_options_default(&options);
  options.reduction = LOL_REDUCTION_SUM;
  options.cone_sharpness = 0.01f; /* the support form: a step inside the cone costs exactly 0 */
  status = lol_loss(&options, &shape, pred, prev, NULL, radius, NULL, &loss, emerge, vanish, grad);
  if (status != LOL_OK) {
    fprintf(stderr, "lol_loss failed: %s: %s\n", lol_status_string(status), lol_last_error());
    return EXIT_FAILURE;
  }
  printf("lol %s (%s): L = %g\n", lol_version_string(), lol_simd_target(), loss);
  for (b = 0; b < B; ++b)
    printf("  sample %d: emerge %g, vanish %g\n", b, emerge[b], vanish[b]);

  /* Bad input gets a status and a message, and writes nothing. */
  shape.height = 0;
  status = lol_loss(&options, &shape, pred, prev, NULL, radius, NULL, &loss, NULL, NULL, NULL);
  printf("with height 0: %s: %s\n", lol_status_string(status), lol_last_error());
  if (status != LOL_ERR_SHAPE) return EXIT_FAILURE;
  /* The square that stayed in its cone costs nothing; the one that jumped does. */
  return (emerge[0] == 0.0f && vanish[0] == 0.0f && emerge[1] > 0.0f && vanish[1] > 0.0f)
             ? EXIT_SUCCESS
             : EXIT_FAILURE;
}
