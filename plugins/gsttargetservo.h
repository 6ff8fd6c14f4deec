/* colorservo — targetservo: two-phase pan-tilt visual servo and target localisation
 * (paper section 3). See gsttargetservo.c for the element documentation. */
#ifndef __GST_TARGET_SERVO_H__
#define __GST_TARGET_SERVO_H__

#include <gst/gst.h>
#include <gst/base/gstbasetransform.h>
#include <gst/video/video.h>

G_BEGIN_DECLS

#define GST_TYPE_TARGET_SERVO (gst_target_servo_get_type ())
G_DECLARE_FINAL_TYPE (GstTargetServo, gst_target_servo, GST, TARGET_SERVO,
    GstBaseTransform)

#define GST_TYPE_TARGET_SERVO_MODE (gst_target_servo_mode_get_type ())
GType gst_target_servo_mode_get_type (void);

/**
 * GstTargetServoMode:
 * @GST_TARGET_SERVO_MODE_PAN_TILT: servo a pan-tilt head (commands on the control pad)
 * @GST_TARGET_SERVO_MODE_STATIC: static camera: no commands, localisation only
 */
typedef enum {
  GST_TARGET_SERVO_MODE_PAN_TILT,
  GST_TARGET_SERVO_MODE_STATIC,
} GstTargetServoMode;

#define GST_TYPE_TARGET_SERVO_COMMAND (gst_target_servo_command_get_type ())
GType gst_target_servo_command_get_type (void);

/**
 * GstTargetServoCommand:
 * @GST_TARGET_SERVO_COMMAND_VEL: velocity commands (mode=vel, deg/s)
 * @GST_TARGET_SERVO_COMMAND_ABS: absolute position commands (mode=abs, deg)
 */
typedef enum {
  GST_TARGET_SERVO_COMMAND_VEL,
  GST_TARGET_SERVO_COMMAND_ABS,
} GstTargetServoCommand;

GST_ELEMENT_REGISTER_DECLARE (targetservo);

G_END_DECLS
#endif /* __GST_TARGET_SERVO_H__ */
