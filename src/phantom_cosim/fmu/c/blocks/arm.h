/* The arm of the plant and of the controller, from the block's parameters. */
#ifndef PHANTOM_ARM_H
#define PHANTOM_ARM_H

#include "native.h"
#include "phantom_equations.h"

/* RobotParameters(...).validated() and PhantomRobot(...): every parameter the block has as a
 * variable, the published value of the others, each checked against its range in order, then
 * the constant combinations. NULL, or why not (a new text naming the first bad value). */
char *arm_from_parameters(const Instance *c, PhantomArm *arm);

#endif
